// The staging command line as a user runs it: fv-gen, then fv-build --stage-only.

#include "../support/TestUtil.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

using fv::test::runTool;

namespace {
nlohmann::json stage(const std::filesystem::path& in, const std::filesystem::path& out) {
  const auto r = runTool("fv-build", {"--stage-only", in.string(), "-o", out.string()});
  EXPECT_EQ(r.status, 0) << r.err;
  return nlohmann::json::parse(r.out);
}
void expectOneLineError(const fv::test::RunResult& r, const std::string& mention) {
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(r.out.empty()) << r.out;
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  EXPECT_NE(r.err.find(mention), std::string::npos) << r.err;
}
}  // namespace

TEST(StageCli, KeepsTheGeneratedCount) {
  fv::test::ScratchDir d;
  for (const std::string kind : {"assembly", "isosurface", "scan"}) {
    const auto ply = d / (kind + ".ply");
    const auto g = runTool("fv-gen", {kind, "--triangles", "60000", "--seed", "1", "-o", ply.string(), "-q"});
    ASSERT_EQ(g.status, 0) << g.err;
    const auto j = stage(ply, d / ("st-" + kind));
    EXPECT_NEAR(j["triangles_kept"].get<double>(), 60000.0, 600.0) << kind;
    EXPECT_TRUE(std::filesystem::exists(d / ("st-" + kind) / "soup.fvs"));
    EXPECT_TRUE(std::filesystem::exists(d / ("st-" + kind) / "stage.json"));
  }
}

TEST(StageCli, ReportsDroppedTrianglesByReason) {
  fv::test::ScratchDir d;
  const auto ply = d / "bad.ply";
  ASSERT_EQ(runTool("fv-gen", {"assembly", "--triangles", "100000", "--seed", "1", "--degenerate", "0.1",
                               "--nonfinite", "0.01", "-o", ply.string(), "-q"})
                .status,
            0);
  const auto j = stage(ply, d / "st");
  EXPECT_EQ(j["triangles_read"].get<int>(), 100000);
  EXPECT_EQ(j["dropped"]["nonfinite"].get<int>(), 1000);
  EXPECT_EQ(j["dropped"]["degenerate"].get<int>(), 3334);  // repeated vertex
  EXPECT_EQ(j["dropped"]["collinear"].get<int>(), 3333);
  // Exact duplicates (3333 of them) are valid triangles here; fv-build removes them.
  EXPECT_EQ(j["triangles_kept"].get<int>(), 100000 - 1000 - 3334 - 3333);
}

TEST(StageCli, LargeOffsetIsKeptInDoublePrecision) {
  fv::test::ScratchDir d;
  const auto ply = d / "far.ply";
  ASSERT_EQ(runTool("fv-gen", {"scan", "--triangles", "5000", "--offset", "1e7", "0", "-2e6", "-o", ply.string(), "-q"})
                .status,
            0);
  const auto j = stage(ply, d / "st");
  EXPECT_GT(j["bounds"]["min"][0].get<double>(), 1e7 - 80.0);
  EXPECT_LT(j["bounds"]["min"][0].get<double>(), 1e7 - 60.0);
  EXPECT_NEAR(j["bounds"]["min"][2].get<double>(), -2e6, 1e-3);
  EXPECT_NEAR(j["bounds"]["max"][2].get<double>(), -2e6 + 260.0, 1e-3);
}

TEST(StageCli, BadInputFailsCleanlyAndLeavesNothing) {
  fv::test::ScratchDir d;
  expectOneLineError(runTool("fv-build", {"--stage-only", (d / "missing.ply").string(), "-o", (d / "o1").string()}),
                     "missing.ply");
  EXPECT_FALSE(std::filesystem::exists(d / "o1"));

  fv::test::writeFile(d / "trunc.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 10\nproperty float x\n"
                                       "property float y\nproperty float z\nend_header\n\x01\x02");
  expectOneLineError(runTool("fv-build", {"--stage-only", (d / "trunc.ply").string(), "-o", (d / "o2").string()}),
                     "trunc.ply: byte");
  EXPECT_FALSE(std::filesystem::exists(d / "o2"));

  fv::test::writeFile(d / "empty.ply", "");
  expectOneLineError(runTool("fv-build", {"--stage-only", (d / "empty.ply").string(), "-o", (d / "o3").string()}),
                     "empty file");
  fv::test::writeFile(d / "x.xyz", "1 2 3");
  expectOneLineError(runTool("fv-build", {"--stage-only", (d / "x.xyz").string(), "-o", (d / "o4").string()}),
                     "unsupported input format");
  EXPECT_FALSE(std::filesystem::exists(d / "o4"));
}

TEST(StageCli, AFailedRunKeepsThePreviousOutput) {
  fv::test::ScratchDir d;
  const auto ply = d / "a.ply";
  ASSERT_EQ(runTool("fv-gen", {"scan", "--triangles", "2000", "-o", ply.string(), "-q"}).status, 0);
  stage(ply, d / "st");
  const std::string before = fv::test::readFile(d / "st" / "soup.fvs");
  fv::test::writeFile(d / "bad.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                                     "property float z\nend_header\n1 2\n");
  expectOneLineError(runTool("fv-build", {"--stage-only", ply.string(), (d / "bad.ply").string(), "-o", (d / "st").string()}),
                     "bad.ply: line");
  EXPECT_EQ(fv::test::readFile(d / "st" / "soup.fvs"), before);
  for (const auto& e : std::filesystem::directory_iterator(d / "st"))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(GenCli, RejectsBadArguments) {
  fv::test::ScratchDir d;
  EXPECT_NE(runTool("fv-gen", {"teapot", "-o", (d / "x.ply").string()}).status, 0);
  EXPECT_NE(runTool("fv-gen", {"scan", "--triangles", "0", "-o", (d / "x.ply").string()}).status, 0);
  EXPECT_NE(runTool("fv-gen", {"scan", "--degenerate", "2", "-o", (d / "x.ply").string()}).status, 0);
  EXPECT_NE(runTool("fv-gen", {"scan", "-o", "/nonexistent-dir/x.ply"}).status, 0);
  EXPECT_FALSE(std::filesystem::exists(d / "x.ply"));
}
