#include "RenderCompare.h"

#include <fv/build/ForestBuilder.h>
#include <fv/stage/InputFormat.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>

namespace fv::test {

std::filesystem::path buildSmallForest(const ScratchDir& d, const std::string& name,
                                       const std::vector<std::filesystem::path>& inputs, std::uint32_t leafTris,
                                       nlohmann::json* report) {
  ForestBuildOptions o;
  o.params.leafTris = leafTris;
  o.params.voxels = 2048;
  o.params.rays = 16384;
  const std::filesystem::path out = d / (name + ".fvf");
  nlohmann::json r = buildForest(inputs, out, o);
  if (report) *report = std::move(r);
  return out;
}

ReferenceComparison::ReferenceComparison(const std::filesystem::path& forest,
                                         const std::vector<std::filesystem::path>& inputs) {
  Stager stager(mSoup);
  for (const std::filesystem::path& in : inputs) stageInput(in, stager);
  mReference = std::make_unique<RayCastReference>(mSoup.triangles, mSoup.origin());
  DriverOptions o;
  o.ramBudgetBytes = 128ull << 20;
  o.renderer.gpuBudgetBytes = 128ull << 20;
  mDriver = std::make_unique<FrameDriver>(o);
  addForest(mDriver->scene(), mDriver->library(), forest.string());
  propagateTransforms(mDriver->scene());
  if (!mSoup.triangles.empty()) sceneBounds(mDriver->scene(), &mLo, &mHi);  // else nothing to frame: a unit box
}

ReferenceComparison::~ReferenceComparison() = default;

Outcome ReferenceComparison::render(const CompareView& v, const std::string& tag) {
  mDriver->options().tolerancePx = v.tolerancePx;
  const View view = framingView(mLo, mHi, v.azimuthDeg, v.elevationDeg, v.width, v.height, 50, v.distance);
  RenderTarget target(v.width, v.height);
  Outcome r;
  r.stats = mDriver->settle(view, target);
  r.image = target.readColor();
  r.reference = mReference->render(view, Lighting{}, 4);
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
