// The numerical-stability suite: each hard case is built into a forest, rendered by
// the engine at 1 px tolerance (near, and far enough for voxels) and compared with
// the Embree 4x4 reference of the original triangles. None may crash, show NaN or
// leave the error bound justified next to it.
//
// Bounds: a 1-sample-per-pixel raster against a 4x4 box-filtered reference loses
// 3-8 dB on edges alone at 256x192 (every silhouette pixel is a partial-coverage
// pixel in the reference and all-or-nothing here), so flat-shaded simple scenes land
// at 30-50 dB and detailed ones lower. Each bound sits a few dB under what was
// measured (printed by the test) and well above what a misplaced node, a wrong
// shader class or a NaN (a block of wrong colour) gives: under 15 dB.

#include "../support/GlTestWindow.h"
#include "../support/PlyFixture.h"
#include "../support/RenderCompare.h"
#include "../support/TestUtil.h"

#include <fv/stage/InputFormat.h>
#include <fv/stage/Stager.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>

namespace fs = std::filesystem;
using fv::test::buildSmallForest;
using fv::test::Outcome;
using fv::test::runTool;
using fv::test::voxels;

namespace {

struct Tri {
  glm::dvec3 p[3];
  glm::vec3 n{0, 0, 1};
  glm::u8vec3 c{200, 200, 200};
};

fs::path writeModel(const fv::test::ScratchDir& d, const std::string& name, const std::vector<Tri>& tris) {
  fv::test::PlyFixture ply;
  ply.doublePositions = true;
  for (const Tri& t : tris) {
    std::vector<std::int64_t> face;
    for (const glm::dvec3& p : t.p) {
      face.push_back(static_cast<std::int64_t>(ply.vertices.size()));
      ply.vertices.push_back({p.x, p.y, p.z, t.n.x, t.n.y, t.n.z, t.c.r, t.c.g, t.c.b});
    }
    ply.faces.push_back(face);
  }
  const fs::path path = d / (name + ".ply");
  fv::test::writeFile(path, ply.build());
  return path;
}

// A w x h grid of quads over [x0, x1] x [y0, y1] at height z, colour from `color(i, j)`.
template <class Color>
void addGrid(std::vector<Tri>& out, int w, int h, double x0, double x1, double y0, double y1, double z, glm::vec3 n,
             Color color) {
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const double ax = x0 + (x1 - x0) * i / w, bx = x0 + (x1 - x0) * (i + 1) / w;
      const double ay = y0 + (y1 - y0) * j / h, by = y0 + (y1 - y0) * (j + 1) / h;
      const glm::u8vec3 c = color(i, j);
      const bool up = n.z >= 0;  // counter-clockwise seen from the side the normal faces
      if (up) {
        out.push_back({{{ax, ay, z}, {bx, ay, z}, {bx, by, z}}, n, c});
        out.push_back({{{ax, ay, z}, {bx, by, z}, {ax, by, z}}, n, c});
      } else {
        out.push_back({{{ax, ay, z}, {bx, by, z}, {bx, ay, z}}, n, c});
        out.push_back({{{ax, ay, z}, {ax, by, z}, {bx, by, z}}, n, c});
      }
    }
}

glm::dvec3 meanCovered(const fv::Image& img) {
  glm::dvec3 s(0.0);
  double n = 0;
  for (const glm::vec4& p : img.pixels)
    if (p.a > 0.5f) s += glm::dvec3(p), n += 1;
  return n > 0 ? s / n : s;
}

}  // namespace

TEST(HardCases, ModelAtAnOffsetOf1e7) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path ply = d / "far.ply";
  ASSERT_EQ(runTool("fv-gen", {"scan", "--triangles", "40000", "--offset", "1e7", "1e7", "0", "-o", ply.string(), "-q"}).status, 0);
  const fs::path forest = buildSmallForest(d, "far", {ply});
  fv::test::ReferenceComparison cmp(forest, {ply});
  const Outcome nearView = cmp.render(30, 20, 1.0, "offset 1e7, framing");
  const Outcome farView = cmp.render(30, 20, 4.0, "offset 1e7, 4x distance");
  EXPECT_GT(voxels(farView), 0u);
  // Measured 39.3 / 42.3 dB, as at the origin: float rounding at 1e7 would show as
  // cracks and jitter and cost far more than the 8 dB of slack.
  EXPECT_GT(nearView.error.psnr, 31.0);
  EXPECT_GT(farView.error.psnr, 34.0);
  EXPECT_LT(nearView.error.coverageError, 0.02);
}

TEST(HardCases, SliversWithAspectRatio1e4) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  // 8000 slivers of 1 x 1e-4 side by side make a square in red and blue stripes.
  std::vector<Tri> tris;
  const int n = 8000;
  const double w = 1.0 / n;
  for (int i = 0; i < n; ++i) {
    const glm::u8vec3 c = (i / 800) % 2 ? glm::u8vec3(220, 40, 30) : glm::u8vec3(40, 60, 220);
    const double y0 = i * w, y1 = (i + 1) * w;
    tris.push_back({{{0, y0, 0}, {1, y0, 0}, {1, y1, 0}}, {0, 0, 1}, c});
    tris.push_back({{{0, y0, 0}, {1, y1, 0}, {0, y1, 0}}, {0, 0, 1}, c});
  }
  const fs::path ply = writeModel(d, "slivers", tris);
  const fs::path forest = buildSmallForest(d, "slivers", {ply});
  fv::test::ReferenceComparison cmp(forest, {ply});
  const Outcome a = cmp.render(20, 50, 1.0, "slivers, framing");
  const Outcome b = cmp.render(20, 50, 3.0, "slivers, 3x distance");
  // Measured 34.1 / 37.8 dB. Before the sampler padded zero-thickness boxes this
  // flat model got no voxels at all and showed nothing: 14 dB, coverage error 0.25.
  EXPECT_GT(a.error.psnr, 30.0);
  EXPECT_GT(b.error.psnr, 34.0);
  EXPECT_LT(a.error.coverageError, 0.02);
}

TEST(HardCases, DegenerateDuplicateAndNonFiniteTriangles) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path ply = d / "bad.ply";
  ASSERT_EQ(runTool("fv-gen", {"isosurface", "--triangles", "40000", "--degenerate", "0.1", "--nonfinite", "0.02", "-o",
                               ply.string(), "-q"}).status, 0);
  nlohmann::json report;
  const fs::path forest = buildSmallForest(d, "bad", {ply}, 256, &report);
  EXPECT_GT(report["dropped"]["nonfinite"].get<std::uint64_t>(), 0u);
  EXPECT_GT(report["dropped"]["duplicate"].get<std::uint64_t>() + report["dropped"]["degenerate"].get<std::uint64_t>() +
                report["dropped"]["collinear"].get<std::uint64_t>(),
            0u);
  fv::test::ReferenceComparison cmp(forest, {ply});
  const Outcome a = cmp.render(35, 25, 1.0, "degenerate/duplicate/NaN, framing");
  const Outcome b = cmp.render(35, 25, 3.0, "degenerate/duplicate/NaN, 3x distance");
  EXPECT_GT(voxels(b), 0u);
  // Measured 32.2 / 35.5 dB; a detailed isosurface, edges everywhere.
  EXPECT_GT(a.error.psnr, 28.0);
  EXPECT_GT(b.error.psnr, 30.0);
}

TEST(HardCases, CoplanarOverlappingSheetsOfDifferentColours) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  std::vector<Tri> tris;
  addGrid(tris, 20, 20, 0, 1, 0, 1, 0, {0, 0, 1}, [](int, int) { return glm::u8vec3(230, 0, 0); });
  addGrid(tris, 20, 20, 0.5, 1.5, 0, 1, 0, {0, 0, 1}, [](int, int) { return glm::u8vec3(0, 230, 0); });
  const fs::path ply = writeModel(d, "coplanar", tris);
  const fs::path forest = buildSmallForest(d, "coplanar", {ply}, 64);
  fv::test::ReferenceComparison cmp(forest, {ply});
  for (double dist : {1.0, 4.0}) {
    const Outcome o = cmp.render(15, 55, dist, "coplanar sheets, distance " + std::to_string(dist));
    // Which sheet wins in the overlap is undefined (z-fighting, in the reference too),
    // so the test asks for the right coverage and for colours that come from the
    // sheets only: red, green or a mix of them lit the same way — never blue, never
    // the background inside.
    EXPECT_LT(o.error.coverageError, 0.02);
    std::size_t blue = 0;
    for (const glm::vec4& p : o.image.pixels)
      if (p.a > 0.5f && p.b >= 0.03f) ++blue;
    EXPECT_EQ(blue, 0u);
  }
}

TEST(HardCases, ThinTwoSidedSheetShowsBothColours) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  std::vector<Tri> tris;
  const double t = 1e-4;  // thickness, far below a voxel
  addGrid(tris, 16, 16, 0, 1, 0, 1, t, {0, 0, 1}, [](int, int) { return glm::u8vec3(230, 30, 20); });
  addGrid(tris, 16, 16, 0, 1, 0, 1, -t, {0, 0, -1}, [](int, int) { return glm::u8vec3(20, 40, 230); });
  const fs::path ply = writeModel(d, "sheet", tris);
  const fs::path forest = buildSmallForest(d, "sheet", {ply}, 64);
  fv::test::ReferenceComparison cmp(forest, {ply});
  for (double dist : {1.0, 4.0}) {
    const Outcome top = cmp.render(30, 50, dist, "two-sided sheet from above, distance " + std::to_string(dist));
    const Outcome bottom = cmp.render(30, -50, dist, "two-sided sheet from below, distance " + std::to_string(dist));
    const glm::dvec3 up = meanCovered(top.image), down = meanCovered(bottom.image);
    EXPECT_GT(up.r, 2.0 * up.b) << "red from above";
    EXPECT_GT(down.b, 2.0 * down.r) << "blue from below";
    // Measured 34.3-49.5 dB.
    EXPECT_GT(top.error.psnr, 30.0);
    EXPECT_GT(bottom.error.psnr, 30.0);
  }
}

TEST(HardCases, FlatModelOfZeroThickness) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  std::vector<Tri> tris;
  addGrid(tris, 64, 64, 0, 10, 0, 10, 5, {0, 0, 1}, [](int i, int j) {
    return ((i / 8 + j / 8) & 1) ? glm::u8vec3(240, 200, 40) : glm::u8vec3(40, 90, 200);
  });
  const fs::path ply = writeModel(d, "flat", tris);
  const fs::path forest = buildSmallForest(d, "flat", {ply}, 128);
  fv::test::ReferenceComparison cmp(forest, {ply});
  const Outcome a = cmp.render(25, 40, 1.0, "flat, framing");
  const Outcome b = cmp.render(25, 40, 4.0, "flat, 4x distance");
  // Measured 32.3 / 38.6 dB (voxels at both distances).
  EXPECT_GT(voxels(b), 0u);
  EXPECT_GT(a.error.psnr, 28.0);
  EXPECT_GT(b.error.psnr, 34.0);
}

TEST(HardCases, SingleTriangleModel) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path ply = writeModel(d, "one", {{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0.5}}, {0, -0.447f, 0.894f}, {240, 140, 30}}});
  const fs::path forest = buildSmallForest(d, "one", {ply});
  fv::test::ReferenceComparison cmp(forest, {ply});
  const Outcome a = cmp.render(200, 30, 1.0, "single triangle");
  EXPECT_GT(a.error.psnr, 35.0);  // measured 39.9 dB
  EXPECT_LT(a.error.coverageError, 0.02);
}

TEST(HardCases, EmptyModelBuildsAndRendersNothing) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path ply = writeModel(d, "empty", {});
  const fs::path forest = buildSmallForest(d, "empty", {ply});
  fv::test::ReferenceComparison cmp(forest, {ply});
  const Outcome a = cmp.render(30, 30, 1.0, "empty model");
  EXPECT_EQ(a.stats.refine.drawn, 0u);
  EXPECT_EQ(a.error.coverageError, 0.0);
  EXPECT_GT(a.error.psnr, 45.0);  // background against background
}

TEST(HardCases, OneHugeTriangleSpanningEveryNode) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path scan = d / "scan.ply";
  ASSERT_EQ(runTool("fv-gen", {"scan", "--triangles", "30000", "-o", scan.string(), "-q"}).status, 0);
  fv::MemorySoup soup;
  fv::Stager stager(soup);
  fv::stageInput(scan, stager);
  const glm::dvec3 lo = stager.boundsMin(), hi = stager.boundsMax(), c = 0.5 * (lo + hi), e = hi - lo;
  // Through the middle of the box and well past it on every side: clipped into every node.
  const fs::path huge = writeModel(d, "huge", {{{{c.x - 2 * e.x, c.y - 2 * e.y, c.z - 0.3 * e.z},
                                                 {c.x + 2 * e.x, c.y - 2 * e.y, c.z + 0.3 * e.z},
                                                 {c.x, c.y + 3 * e.y, c.z}},
                                                {0, -0.15f, 0.99f},
                                                {90, 200, 90}}});
  const fs::path forest = buildSmallForest(d, "huge", {scan, huge});
  fv::test::ReferenceComparison cmp(forest, {scan, huge});
  const Outcome a = cmp.render(35, 30, 1.0, "huge triangle, framing");
  const Outcome b = cmp.render(35, 30, 3.0, "huge triangle, 3x distance");
  // Measured 40.4 / 42.0 dB.
  EXPECT_GT(a.error.psnr, 32.0);
  EXPECT_GT(b.error.psnr, 37.0);
  EXPECT_LT(b.error.coverageError, 0.03);
}
