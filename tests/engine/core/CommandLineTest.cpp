#include <fv/core/CommandLine.h>

#include <gtest/gtest.h>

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
