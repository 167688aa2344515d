// The ground truth checked against the engine, and the accuracy target on a real
// model. The Embree reference (tests/support/RayCastReference) and the GL renderer
// are independent paths to the same image: at full resolution they must agree up to
// what 1 sample per pixel against 4x4 costs on edges. A real CAD model, built at the
// paper's parameters, must meet issue 5's target at 1 px: PSNR >= 32 dB, SSIM >= 0.95.

#include "../support/GlTestWindow.h"
#include "../support/RayCastReference.h"
#include "../support/RenderCompare.h"
#include "../support/TestUtil.h"

#include <fv/build/ForestBuilder.h>
#include <fv/format/Octahedral.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cmath>

namespace fs = std::filesystem;
using fv::test::CompareView;

TEST(GroundTruth, EmbreeReferenceAgreesWithTheFullResolutionRaster) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  for (const std::string kind : {"scan", "assembly"}) {
    const fs::path ply = d / (kind + ".ply");
    ASSERT_EQ(fv::test::runTool("fv-gen", {kind, "--triangles", "60000", "-o", ply.string(), "-q"}).status, 0);
    const fs::path forest = fv::test::buildSmallForest(d, kind, {ply}, 2048);
    CompareView v;
    v.tolerancePx = 0;  // every leaf: the original triangles, quantized
    v.width = 320;
    v.height = 240;
    const fv::test::Outcome o = fv::test::ReferenceComparison(forest, {ply}).render(v, kind + ", full resolution vs Embree 4x4");
    // Measured 40.5 (scan) / 40.2 dB (assembly): the difference is edge aliasing at
    // 1 sample per pixel and 21-bit position / 8-bit colour quantization. A wrong
    // transform, winding or shading term costs 10 dB or more.
    EXPECT_GT(o.error.psnr, 36.0) << kind;
    EXPECT_GT(o.error.ssim, 0.95) << kind;
    EXPECT_LT(o.error.coverageError, 0.01) << kind;
  }
}

TEST(GroundTruth, RealCadModelMeetsTheTargetAtOnePixel) {
  FV_REQUIRE_GL();
  const fs::path model = "/usr/share/assimp/models/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb";
  if (!fs::exists(model)) GTEST_SKIP() << "assimp-testmodels not installed";
  fv::test::ScratchDir d;
  const fs::path forest = d / "engine.fvf";
  fv::buildForest({model}, forest, fv::ForestBuildOptions{});  // the paper's parameters
  fv::test::ReferenceComparison cmp(forest, {model});
  for (double distance : {1.0, 3.0}) {
    CompareView v;
    v.distance = distance;
    v.width = 512;
    v.height = 384;
    const fv::test::Outcome o = cmp.render(v, "2CylinderEngine at 1 px, distance " + std::to_string(distance));
    EXPECT_GT(o.error.psnr, 32.0);  // measured 37.4 (framing, all leaves) and 41.8 dB (3x, voxels)
    EXPECT_GT(o.error.ssim, 0.95);
  }
}

// fv-reference --count-visible: which triangles a view's samples hit. A square in
// front, the same square behind it, and one outside the view: only the front
// square's two triangles are seen, by every sample that covers it.
TEST(GroundTruth, TheReferenceCountsTheTrianglesAViewShows) {
  std::vector<fv::StagedTriangle> soup;
  const auto square = [&](float y, float x0) {
    const float c[4][2] = {{x0 - 1, -1}, {x0 + 1, -1}, {x0 + 1, 1}, {x0 - 1, 1}};
    static constexpr int kTriangles[2][3] = {{0, 1, 2}, {0, 2, 3}};
    for (const auto& t : kTriangles) {
      fv::StagedTriangle s{};
      for (int k = 0; k < 3; ++k) {
        s.p[k][0] = c[t[k]][0], s.p[k][1] = y, s.p[k][2] = c[t[k]][1];
        s.n[k] = fv::octEncode({0, -1, 0});
        s.c[k] = 0xffffffffu;
      }
      soup.push_back(s);
    }
  };
  square(0.0f, 0.0f);    // triangles 0, 1: in front
  square(2.0f, 0.0f);    // 2, 3: behind them
  square(0.0f, 100.0f);  // 4, 5: outside the view
  fv::RayCastReference ref(soup, glm::dvec3(0.0));  // every thread: rows set bytes at once
  fv::View v;  // from -y toward the origin
  v.eye = {0, -10, 0};
  v.width = 64, v.height = 48;
  fv::RayCastReference::Visible visible;
  const fv::Image img = ref.render(v, fv::Lighting{}, 2, &visible);
  ASSERT_EQ(visible.seen.size(), 6u);
  EXPECT_EQ(visible.seen, (std::vector<std::uint8_t>{1, 1, 0, 0, 0, 0}));
  EXPECT_EQ(visible.triangles(), 2u);
  // The square is 2 units wide at 10: 2 / (2 * 10 * tan 25deg) of the height, 4 samples a pixel.
  const double side = 2.0 / v.pixelSizeAt(10.0) * 2.0;
  EXPECT_NEAR(double(visible.coveredSamples), side * side, 4.0 * side);
  EXPECT_EQ(ref.render(v, fv::Lighting{}, 2).pixels, img.pixels);  // without: the same picture
}

// Rays start near the model, found in double: Embree takes no origin beyond about
// 1.8e18 (an eye at 1e20 ended the process on its assertion), and from far off a
// float direction misses by its rounding times the distance (6e4 units from 1e12).
// The square of the test above, seen from 1e12 with a field of view as narrow as
// 10 units away sees it wide (a flat square facing the eye: the same picture),
// and from 1e20, where doubles cannot resolve it, as background.
TEST(GroundTruth, TheReferenceSeesFromAfar) {
  std::vector<fv::StagedTriangle> soup;
  const float c[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (const auto& t : {std::array<int, 3>{0, 1, 2}, std::array<int, 3>{0, 2, 3}}) {
    fv::StagedTriangle s{};
    for (int k = 0; k < 3; ++k) {
      s.p[k][0] = c[t[k]][0], s.p[k][1] = 0.0f, s.p[k][2] = c[t[k]][1];
      s.n[k] = fv::octEncode({0, -1, 0});
      s.c[k] = 0xffffffffu;
    }
    soup.push_back(s);
  }
  fv::RayCastReference ref(soup, glm::dvec3(0.0));
  const auto covered = [&](double distance, double halfHeight) {
    fv::View v;
    v.eye = {0, -distance, 0};
    v.width = 64, v.height = 48;
    v.fovYDeg = 2.0 * std::atan(halfHeight / distance) * 180.0 / 3.14159265358979323846;
    fv::RayCastReference::Visible visible;
    ref.render(v, fv::Lighting{}, 2, &visible);
    return visible.coveredSamples;
  };
  const std::uint64_t near = covered(10.0, 2.0);
  EXPECT_NEAR(double(near), 48.0 * 48.0, 200.0);  // half the height square, 2 x 2 samples a pixel
  EXPECT_NEAR(double(covered(1e12, 2.0)), double(near), 0.02 * double(near));
  EXPECT_EQ(covered(1e20, 2.0 * 1e20 / 10.0), 0u);
}
