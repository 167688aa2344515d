#include "RenderCompare.h"

#include "RayCastReference.h"

#include <fv/build/ForestBuilder.h>
#include <fv/stage/InputFormat.h>
#include <fv/stage/Stager.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>

namespace fv::test {

std::filesystem::path buildSmallForest(const ScratchDir& d, const std::string& name,
                                       const std::vector<std::filesystem::path>& inputs, std::uint32_t leafTris) {
  ForestBuildOptions o;
  o.params.leafTris = leafTris;
  o.params.voxels = 2048;
  o.params.rays = 16384;
  const std::filesystem::path out = d / (name + ".fvf");
  buildForest(inputs, out, o);
  return out;
}

Outcome renderAndCompare(const std::filesystem::path& forest, const std::vector<std::filesystem::path>& inputs,
                         const CompareView& v, const std::string& tag) {
  DriverOptions o;
  o.tolerancePx = v.tolerancePx > 0 ? v.tolerancePx : 1e-9;  // 0: every leaf
  o.ramBudgetBytes = 128ull << 20;
  o.renderer.gpuBudgetBytes = 128ull << 20;
  FrameDriver driver(o);
  addForest(driver.scene(), driver.library(), forest.string());
  propagateTransforms(driver.scene());
  MemorySoup soup;
  Stager stager(soup);
  for (const std::filesystem::path& in : inputs) stageInput(in, stager);
  glm::dvec3 lo, hi;
  sceneBounds(driver.scene(), &lo, &hi);
  if (soup.triangles.empty()) lo = glm::dvec3(-1.0), hi = glm::dvec3(1.0);  // nothing to frame
  const View view = framingView(lo, hi, v.azimuthDeg, v.elevationDeg, v.width, v.height, 50, v.distance);
  RenderTarget target(v.width, v.height);
  Outcome r;
  r.stats = driver.settle(view, target);
  r.image = target.readColor();
  RayCastReference ref(soup.triangles, soup.origin());
  r.reference = ref.render(view, Lighting{}, 4);
  r.error = compareImages(r.image, r.reference);
  std::printf("%s: PSNR %.2f dB, SSIM %.4f, coverage error %.4f; %llu voxels, %llu triangles, avg voxel %.2f px\n",
              tag.c_str(), r.error.psnr, r.error.ssim, r.error.coverageError,
              static_cast<unsigned long long>(voxels(r)), static_cast<unsigned long long>(r.stats.refine.prims[3]),
              r.stats.refine.averageVoxelPx());
  std::size_t nonFinite = 0;
  for (const glm::vec4& p : r.image.pixels)
    if (!(std::isfinite(p.r) && std::isfinite(p.g) && std::isfinite(p.b))) ++nonFinite;
  EXPECT_EQ(nonFinite, 0u) << tag;
  EXPECT_TRUE(std::isfinite(r.stats.refine.averageVoxelPx()) && std::isfinite(r.stats.refine.maxVoxelPx)) << tag;
  EXPECT_EQ(r.stats.badNodes, 0u) << tag;
  return r;
}

}  // namespace fv::test
