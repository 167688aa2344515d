#include <fv/core/CommandLine.h>

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace {

// Parses `args` with one string option, one number and one flag; the status
// parse() returns, or -1 when the run would go on.
int parseWith(std::vector<std::string> args) {
  CLI::App app{"t"};
  std::string out;
  double number = 1.0;
  bool flag = false;
  app.add_option("--out", out, "a path");
  app.add_option("--number", number, "a number");
  app.add_flag("--flag", flag, "a flag");
  args.insert(args.begin(), "t");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  const auto status = fv::cli::parse(app, static_cast<int>(argv.size()), argv.data(), "t");
  return status ? *status : -1;
}

}  // namespace

// `--json ''` wrote nothing without a word and `--out ''` wrote into the current
// directory: an empty value is an argument error, as a missing one is.
TEST(CommandLine, AnEmptyValueIsRefused) {
  EXPECT_EQ(parseWith({}), -1);
  EXPECT_EQ(parseWith({"--out", "x", "--flag"}), -1);
  EXPECT_EQ(parseWith({"--out", ""}), 1);
  EXPECT_EQ(parseWith({"--out="}), 1);
  EXPECT_EQ(parseWith({"--out=", "--flag"}), 1);  // CLI11 would take "--flag" for the path
  EXPECT_EQ(parseWith({"--out=x"}), -1);
  EXPECT_EQ(parseWith({"--number", "nan"}), 1);
  EXPECT_EQ(parseWith({"--number", "2", "--flag"}), -1);
}

// An integer option takes "1e6" as numbers are written elsewhere (CLI11 read no
// exponent and said "not in range"), and a fraction is an argument error.
TEST(CommandLine, AnIntegerMayBeWrittenWithAnExponent) {
  const auto parsed = [](const std::string& value, int* rays, std::uint64_t* seed) {
    CLI::App app{"t"};
    app.add_option("--rays", *rays, "an integer")->check(CLI::Range(256, 1 << 28));
    app.add_option("--seed", *seed, "a seed")->check(fv::cli::unsigned64());
    std::vector<std::string> args{"t", "--rays", value, "--seed", value};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    const auto status = fv::cli::parse(app, static_cast<int>(argv.size()), argv.data(), "t");
    return status ? *status : -1;
  };
  int rays = 0;
  std::uint64_t seed = 0;
  EXPECT_EQ(parsed("1e3", &rays, &seed), -1);
  EXPECT_EQ(rays, 1000);
  EXPECT_EQ(seed, 1000u);
  EXPECT_EQ(parsed("2.5E5", &rays, &seed), -1);
  EXPECT_EQ(rays, 250000);
  EXPECT_EQ(parsed("4096", &rays, &seed), -1);
  EXPECT_EQ(rays, 4096);
  EXPECT_EQ(parsed("300.0", &rays, &seed), -1);
  EXPECT_EQ(rays, 300);
  EXPECT_EQ(parsed("1e9", &rays, &seed), 1);     // out of range, as before
  EXPECT_EQ(parsed("25600e-2", &rays, &seed), -1);
  EXPECT_EQ(rays, 256);
  EXPECT_EQ(parsed("2.56e-2", &rays, &seed), 1);  // not an integer
  EXPECT_EQ(parsed("300.5", &rays, &seed), 1);   // not an integer
  EXPECT_EQ(parsed("1e400", &rays, &seed), 1);   // not finite
  EXPECT_EQ(parsed("abc", &rays, &seed), 1);
  EXPECT_EQ(parsed(" 1000", &rays, &seed), 1);
  EXPECT_EQ(parsed("01000", &rays, &seed), -1);  // decimal, not CLI11's octal 512
  EXPECT_EQ(rays, 1000);
  EXPECT_EQ(seed, 1000u);
  // Worked out as text: exact beyond 2^53, where a double holds every other integer.
  EXPECT_EQ(parsed("0.0", &rays, &seed), 1);  // 0 rays is out of range
  CLI::App app{"t"};
  app.add_option("--seed", seed, "a seed")->check(fv::cli::unsigned64());
  std::vector<std::string> args{"t", "--seed", "1234567890123456.7e1"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  EXPECT_FALSE(fv::cli::parse(app, static_cast<int>(argv.size()), argv.data(), "t"));
  EXPECT_EQ(seed, 12345678901234567u);
  EXPECT_EQ(parsed("", &rays, &seed), 1);
  EXPECT_EQ(parsed("-1e3", &rays, &seed), 1);
}
