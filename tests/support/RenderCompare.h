#pragma once
// Renders a forest with the engine under Xvfb and compares the frame with the Embree
// 4x4 reference of the original triangles: the accuracy tests' common step. The
// model is staged and its BVH built once per comparison, however many views follow.

#include "RayCastReference.h"
#include "TestUtil.h"

#include <FrameDriver.h>

#include <fv/image/Image.h>
#include <fv/image/ImageMetrics.h>
#include <fv/stage/Stager.h>

#include <nlohmann/json_fwd.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace fv::test {

// A forest of small nodes (leaves of `leafTris`, 2048 voxels, 16K rays) so that a
// test model of tens of thousands of triangles has a few levels of voxels. The build
// report goes to `report` when given.
std::filesystem::path buildSmallForest(const ScratchDir& d, const std::string& name,
                                       const std::vector<std::filesystem::path>& inputs, std::uint32_t leafTris = 256,
                                       nlohmann::json* report = nullptr);

struct Outcome {
  ImageError error;
  FrameStats stats;
  Image image, reference;
};

struct CompareView {
  double azimuthDeg = 30, elevationDeg = 20;
  double distance = 1.0;  // multiples of the framing distance
  double tolerancePx = 1.0;  // 0: full resolution
  int width = 256, height = 192;
};

class ReferenceComparison {
 public:
  // `forest` must have been built from `inputs`.
  ReferenceComparison(const std::filesystem::path& forest, const std::vector<std::filesystem::path>& inputs);
  ~ReferenceComparison();

  // Renders the forest (settled: the cut complete) from a framing view of its bounds
  // and compares it with the reference; prints the figures under `tag` and fails the
  // calling test on NaN pixels, non-finite stats or bad nodes.
  Outcome render(const CompareView& v, const std::string& tag);
  // The hard cases' usual 256x192 view at 1 px.
  Outcome render(double azimuth, double elevation, double distance, const std::string& tag) {
    return render(CompareView{azimuth, elevation, distance}, tag);
  }

 private:
  MemorySoup mSoup;
  std::unique_ptr<RayCastReference> mReference;
  std::unique_ptr<FrameDriver> mDriver;
  glm::dvec3 mLo{-1.0}, mHi{1.0};
};

inline std::uint64_t voxels(const Outcome& o) {
  return o.stats.refine.prims[0] + o.stats.refine.prims[1] + o.stats.refine.prims[2];
}

}  // namespace fv::test
