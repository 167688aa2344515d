// The ground truth checked against the engine, and the accuracy target on a real
// model. The Embree reference (tests/support/RayCastReference) and the GL renderer
// are independent paths to the same image: at full resolution they must agree up to
// what 1 sample per pixel against 4x4 costs on edges. A real CAD model, built at the
// paper's parameters, must meet issue 5's target at 1 px: PSNR >= 32 dB, SSIM >= 0.95.

#include "../support/GlTestWindow.h"
#include "../support/RenderCompare.h"
#include "../support/TestUtil.h"

#include <fv/build/ForestBuilder.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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
