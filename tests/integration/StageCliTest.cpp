// The staging command line as a user runs it: fv-gen, then fv-build --stage-only.

#include "../support/StagedInput.h"
#include "../support/TestUtil.h"

#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>
#include <fv/stage/StagedSoup.h>
#include <fv/stage/WeldingSink.h>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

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

// PLY's double positions and a GLB's node translation (its positions float about it).
TEST(StageCli, LargeOffsetIsKeptInDoublePrecision) {
  fv::test::ScratchDir d;
  for (const char* name : {"far.ply", "far.glb"}) {
    const auto ply = d / name;
    ASSERT_EQ(runTool("fv-gen", {"scan", "--triangles", "5000", "--offset", "1e7", "0", "-2e6", "-o", ply.string(), "-q"})
                  .status,
              0);
    const auto j = stage(ply, d / (std::string("st-") + name));
    EXPECT_GT(j["bounds"]["min"][0].get<double>(), 1e7 - 80.0) << name;
    EXPECT_LT(j["bounds"]["min"][0].get<double>(), 1e7 - 60.0) << name;
    EXPECT_NEAR(j["bounds"]["min"][2].get<double>(), -2e6, 1e-3) << name;
    EXPECT_NEAR(j["bounds"]["max"][2].get<double>(), -2e6 + 260.0, 1e-3) << name;
  }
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
  // A FIFO is not read (it would wait for a writer), and not called missing.
  ASSERT_EQ(::mkfifo((d / "pipe.off").c_str(), 0600), 0);
  expectOneLineError(runTool("fv-build", {"--stage-only", (d / "pipe.off").string(), "-o", (d / "o5").string()}),
                     "pipe.off: cannot open: not a regular file");
  EXPECT_FALSE(std::filesystem::exists(d / "o5"));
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

// Every tool's numbers: CLI11's own range checks let NaN through (each comparison
// with it is false), which looped fv-gen forever, asked farvoxels for 2^63 frames and
// reached an Embree assertion in fv-build. Each is now one line and status 1, before
// anything is read or written.
TEST(Cli, NonFiniteAndOutOfRangeNumbersAreOneLineErrors) {
  fv::test::ScratchDir d;
  const std::string ply = (d / "m.ply").string(), out = (d / "out").string();
  const std::vector<std::pair<std::vector<std::string>, std::string>> runs = {
      {{"fv-gen", "scan", "--degenerate", "nan", "-o", ply}, "--degenerate: 'nan' is not a finite number"},
      {{"fv-gen", "scan", "--offset", "nan", "0", "0", "-o", ply}, "--offset"},
      {{"fv-gen", "scan", "--threads", "-1", "-o", ply}, "'-1' is not a number from 0 to 1024"},
      {{"fv-build", ply, "-o", out, "--threads", "1e9"}, "--threads: '1000000000' is not a number from 0 to 1024"},
      {{"fv-build", ply, "-o", out, "--theta-max", "nan"}, "--theta-max"},
      {{"fv-build", ply, "-o", out, "--bogus-flag"}, "--bogus-flag"},
      {{"farvoxels", "--headless", "a.fvf", "--camera-path", "orbit", "--out", out, "--fps", "nan"}, "--fps"},
      {{"farvoxels", "--headless", "a.fvf", "--camera-path", "orbit", "--out", out, "--tolerance", "inf"}, "--tolerance"},
      {{"bench_render", "--forest", "a.fvf", "--distances", "1,0"}, "--distances: '0' is not a number from 0.001 to 1e+06"},
      {{"fv-bench", "--model", ply, "--forest", "a.fvf", "--camera-path", "orbit", "--tolerances", "-1"}, "--tolerances"},
      {{"fv-reference", ply, "-o", (d / "r.png").string(), "--fov", "0"}, "--fov: '0' is not a number from 0.5 to 179"},
      // CLI11 read a seed of -1 as 2^64 - 1, and one past it as 2^64 - 1 too.
      {{"fv-build", ply, "-o", out, "--seed", "-1"}, "--seed: '-1' is not an integer from 0 to 18446744073709551615"},
      {{"fv-build", ply, "-o", out, "--seed", "18446744073709551616"}, "is not an integer"},
      {{"fv-gen", "scan", "--seed", "1.5e0", "-o", ply}, "is not an integer"},  // 1e3 is 1000
      {{"farvoxels", "--headless", "a.fvf", "--camera-path", "orbit", "--out", out, "--max-frames", "0"},
       "--max-frames: '0' is not a number of at least 1"},
      // Outputs are checked before the work, not after it.
      {{"fv-gen", "scan", "-o", d.path().string()}, "is a directory"},
      {{"farvoxels", "a.fvf", "--screenshot", (d / "shot.jpg").string()}, "must be a .png"},
      {{"farvoxels", "a.fvf", "--screenshot", (d / "no" / "shot.png").string()}, "its directory does not exist"},
  };
  for (const auto& [argv, mention] : runs) {
    const auto r = runTool(argv[0], std::vector<std::string>(argv.begin() + 1, argv.end()));
    SCOPED_TRACE(argv[0]);
    expectOneLineError(r, argv[0] + ": error: ");
    EXPECT_NE(r.err.find(mention), std::string::npos) << r.err;
  }
  EXPECT_TRUE(std::filesystem::is_empty(d.path())) << "a rejected run wrote something";
}

// An option the run would ignore is refused, not taken and dropped: build options
// with --stage-only, the bench mode's options in the window, fv-raster's two cuts at
// once, bench_render's fly-in variants without a fly-in, an unknown bench_build class
// (once printed after the table's header).
TEST(Cli, OptionsARunWouldIgnoreAreRefused) {
  fv::test::ScratchDir d;
  const std::string ply = (d / "m.ply").string(), out = (d / "out").string();
  const std::vector<std::pair<std::vector<std::string>, std::string>> runs = {
      {{"fv-build", ply, "-o", out, "--stage-only", "--leaf-tris", "100"}, "--leaf-tris"},
      {{"fv-build", ply, "-o", out, "--stage-only", "--compression", "3"}, "--compression"},
      {{"fv-build", ply, "-o", out, "--stage-only", "--no-leaf-levels"}, "--no-leaf-levels"},
      {{"farvoxels", "a.fvf", "--fps", "3"}, "--fps requires --headless"},
      {{"farvoxels", "a.fvf", "--screenshot", (d / "s.png").string(), "--frames", "png"}, "--frames requires --headless"},
      {{"farvoxels", "a.fvf", "--camera-path", "orbit"}, "--camera-path requires --headless"},
      {{"fv-raster", "a.fvf", "-o", (d / "r.png").string(), "--tolerance", "2", "--level", "3"}, "--tolerance and --level 3 draw two different cuts"},
      {{"bench_render", "--forest", "a.fvf", "--frame-budget", "100"}, "--frame-budget requires --flyin"},
      {{"bench_render", "--forest", "a.fvf", "--http-latency", "5"}, "--http-latency requires --flyin"},
      {{"bench_render", "--forest", "a.fvf", "--flyin", "p.json", "--http-mbps", "5"}, "--http-mbps requires --http-latency"},
      {{"bench_build", "--kinds", "isosurface,teapot"}, "unknown model class 'teapot'"},
  };
  for (const auto& [argv, mention] : runs) {
    const auto r = runTool(argv[0], std::vector<std::string>(argv.begin() + 1, argv.end()));
    SCOPED_TRACE(argv[0]);
    expectOneLineError(r, argv[0] + ": error: ");
    EXPECT_NE(r.err.find(mention), std::string::npos) << r.err;
    EXPECT_EQ(r.out, "");
  }
  EXPECT_TRUE(std::filesystem::is_empty(d.path())) << "a rejected run wrote something";
}

// A report that cannot be written fails the build before it starts: the forest at
// the output is the one that was there (it used to be replaced, then the report
// failed).
TEST(StageCli, AnUnwritableReportKeepsThePreviousForest) {
  fv::test::ScratchDir d;
  const auto a = d / "a.ply", b = d / "b.ply", forest = d / "f.fvf";
  ASSERT_EQ(runTool("fv-gen", {"scan", "--triangles", "2000", "-o", a.string(), "-q"}).status, 0);
  ASSERT_EQ(runTool("fv-gen", {"isosurface", "--triangles", "2000", "-o", b.string(), "-q"}).status, 0);
  const auto built = runTool("fv-build", {a.string(), "-o", forest.string(), "-q"});
  ASSERT_EQ(built.status, 0) << built.err;
  const std::string before = fv::test::readFile(forest / "forest.json");
  fv::test::writeFile(d / "file", "x");
  expectOneLineError(runTool("fv-build", {b.string(), "-o", forest.string(), "-q", "--report", (d / "file" / "r.json").string()}),
                     "cannot create");
  expectOneLineError(runTool("fv-build", {b.string(), "-o", forest.string(), "-q", "--report", d.path().string()}),
                     "is a directory");
  // Never over an input, nor into a forest (this one, or another).
  const std::string model = fv::test::readFile(b);
  expectOneLineError(runTool("fv-build", {b.string(), "-o", (d / "g.fvf").string(), "-q", "--report", b.string()}), "is an input");
  EXPECT_EQ(fv::test::readFile(b), model);
  expectOneLineError(runTool("fv-build", {b.string(), "-o", forest.string(), "-q", "--report", (forest / "r.json").string()}),
                     "inside a forest");
  expectOneLineError(runTool("fv-build", {b.string(), "-o", (d / "g.fvf").string(), "-q", "--report", (forest / "forest.json").string()}),
                     "inside a forest");
  EXPECT_EQ(fv::test::readFile(forest / "forest.json"), before);
  expectOneLineError(runTool("fv-build", {a.string(), "-o", "", "-q"}), "--output: the value is empty");
}

// fv-gen's OBJ, STL and GLB are its PLY's mesh: the same triangles in the same order;
// OBJ and GLB with the same normals and colours, STL with its facets' mean colours in
// 5 bits (read with its facets' own colours; welded, a corner may take a neighbour's
// within WeldingSink's kColourWeld). (The readers' figures in the README are measured
// on such files.)
TEST(GenCli, WritesTheSameMeshAsPlyObjAndStl) {
  fv::test::ScratchDir d;
  std::vector<fv::test::Staged> staged;
  const std::vector<std::string> exts = {"ply", "obj", "stl", "glb"};
  for (const std::string& ext : exts) {
    const auto path = d / ("m." + ext);
    const auto g = runTool("fv-gen", {"scan", "--triangles", "3000", "--seed", "4", "-o", path.string(), "-q"});
    ASSERT_EQ(g.status, 0) << g.err;
    staged.push_back(fv::test::stage(path, fv::StlReadOptions{true}));
  }
  const fv::test::Staged welded = fv::test::stage(d / "m.stl");
  const auto& ply = staged[0].soup.triangles;
  ASSERT_GT(ply.size(), 2900u);
  for (std::size_t f = 1; f < staged.size(); ++f) {
    const auto& other = staged[f].soup.triangles;
    ASSERT_EQ(other.size(), ply.size()) << f;
    for (std::size_t i = 0; i < ply.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        for (int a = 0; a < 3; ++a) ASSERT_NEAR(other[i].p[k][a], ply[i].p[k][a], 1e-4f) << f << " " << i;
        if (exts[f] != "stl") {
          ASSERT_GT(glm::dot(fv::octDecode(other[i].n[k]), fv::octDecode(ply[i].n[k])), 0.9999f) << i;
          ASSERT_EQ(other[i].c[k], ply[i].c[k]) << i;
        } else {
          for (int ch = 0; ch < 3; ++ch) {
            const unsigned sum = fv::rgbaChannel(ply[i].c[0], ch) + fv::rgbaChannel(ply[i].c[1], ch) + fv::rgbaChannel(ply[i].c[2], ch);
            const unsigned five = (sum * 31u + 382u) / 765u;
            ASSERT_EQ(fv::rgbaChannel(other[i].c[k], ch), (five * 255u + 15u) / 31u) << i;
            ASSERT_LE(std::abs(int(fv::rgbaChannel(welded.soup.triangles[i].c[k], ch)) - int(fv::rgbaChannel(other[i].c[k], ch))),
                      fv::kColourWeld) << i;
          }
        }
      }
  }
  // STL's float positions would lose a model to an offset: refused, nothing written.
  const auto r = runTool("fv-gen", {"scan", "--triangles", "100", "--offset", "1e7", "0", "0", "-o", (d / "far.stl").string()});
  expectOneLineError(r, "STL holds float positions");
  EXPECT_FALSE(std::filesystem::exists(d / "far.stl"));
}

namespace {
std::vector<fv::StagedTriangle> soupOf(const std::filesystem::path& stagingDir) {
  fv::SoupReader r(stagingDir / "soup.fvs");
  std::vector<fv::StagedTriangle> t(r.count());
  EXPECT_EQ(r.read(t.data(), t.size()), t.size());
  return t;
}
double meanDegreesBetweenNormals(const std::vector<fv::StagedTriangle>& a, const std::vector<fv::StagedTriangle>& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const float c = glm::dot(fv::octDecode(a[i].n[k]), fv::octDecode(b[i].n[k]));
      sum += std::acos(std::clamp(c, -1.0f, 1.0f)) * 180.0 / 3.14159265358979;
    }
  return sum / (3.0 * a.size());
}
}  // namespace

// STL shares no vertices: fv-build welds its corners by position, so a scan saved as
// STL is lit with the smooth normals its PLY has (fv-gen's, of the surface), and its
// leaves weld (into a smaller forest, with coarser levels); --stl-facet-normals keeps
// each facet's own, flat.
TEST(StageCli, StlCornersAreWeldedForNormalsUnlessFacetNormalsAreAsked) {
  fv::test::ScratchDir d;
  for (const char* ext : {"ply", "stl"}) {
    const auto g = runTool("fv-gen", {"scan", "--triangles", "20000", "--seed", "4", "-o", (d / (std::string("m.") + ext)).string(), "-q"});
    ASSERT_EQ(g.status, 0) << g.err;
  }
  stage(d / "m.ply", d / "ply");
  stage(d / "m.stl", d / "welded");
  const auto r = runTool("fv-build", {"--stage-only", (d / "m.stl").string(), "-o", (d / "facets").string(), "--stl-facet-normals"});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto ply = soupOf(d / "ply"), welded = soupOf(d / "welded"), facets = soupOf(d / "facets");
  ASSERT_EQ(welded.size(), ply.size());
  ASSERT_EQ(facets.size(), ply.size());
  const double weldedOff = meanDegreesBetweenNormals(welded, ply), facetsOff = meanDegreesBetweenNormals(facets, ply);
  // fv-gen's normals are the surface's, not the mesh's: measured 4.9 degrees welded,
  // 11.1 flat.
  EXPECT_LT(weldedOff, 0.5 * facetsOff);
  std::uint64_t bytes[2] = {};
  for (int f = 0; f < 2; ++f) {
    const auto out = d / (f ? "f.fvf" : "w.fvf");
    // Raw payloads: compression takes back some of what facet normals cost.
    std::vector<std::string> args = {(d / "m.stl").string(), "-o", out.string(), "-q", "--voxels", "256", "--rays", "1024",
                                     "--leaf-tris", "1024", "--compression", "0"};
    if (f) args.push_back("--stl-facet-normals");
    const auto b = runTool("fv-build", args);
    ASSERT_EQ(b.status, 0) << b.err;
    bytes[f] = nlohmann::json::parse(fv::test::readFile(out / "build.json"))["bytes_on_disk"].get<std::uint64_t>();
  }
  // Measured 0.70 MB against 1.26 MB.
  EXPECT_LT(bytes[0] * 4, bytes[1] * 3);
}

// A reader's warning (a texture that does not read) is said on stderr, by both
// --stage-only and a build, which goes on; build.json keeps it.
TEST(StageCli, ReadersWarningsAreSaid) {
  fv::test::ScratchDir d;
  fv::test::writeFile(d / "m.mtl", "newmtl lost\nKd 0 0 1\nmap_Kd gone.png\n");
  std::string obj = "mtllib m.mtl\nvt 0 0\nusemtl lost\n";
  for (int i = 0; i < 200; ++i)
    obj += "v " + std::to_string(i) + " 0 0\nv " + std::to_string(i) + " 1 0\nv " + std::to_string(i) + " 0 1\nf -3/1 -2/1 -1/1\n";
  fv::test::writeFile(d / "m.obj", obj);
  auto r = runTool("fv-build", {"--stage-only", (d / "m.obj").string(), "-o", (d / "st").string()});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("fv-build: warning: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("gone.png"), std::string::npos) << r.err;
  r = runTool("fv-build", {(d / "m.obj").string(), "-o", (d / "m.fvf").string(), "-q", "--voxels", "256", "--rays", "1024"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("gone.png"), std::string::npos) << r.err;
  const auto report = nlohmann::json::parse(fv::test::readFile(d / "m.fvf" / "build.json"));
  ASSERT_EQ(report["warnings"].size(), 1u);
}
