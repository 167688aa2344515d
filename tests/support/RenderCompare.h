#pragma once
// Renders a forest with the engine under Xvfb and compares the frame with the Embree
// 4x4 reference of the original triangles: the accuracy tests' common step.

#include "TestUtil.h"

#include <FrameDriver.h>

#include <fv/image/Image.h>
#include <fv/image/ImageMetrics.h>

#include <filesystem>
#include <string>
#include <vector>

namespace fv::test {

// A forest of small nodes (leaves of `leafTris`, 2048 voxels, 16K rays) so that a
// test model of tens of thousands of triangles has a few levels of voxels.
std::filesystem::path buildSmallForest(const ScratchDir& d, const std::string& name,
                                       const std::vector<std::filesystem::path>& inputs, std::uint32_t leafTris = 256);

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

// Renders `forest` (settled: the cut complete) from a framing view of its bounds and
// compares it with the reference ray cast of `inputs`; prints the figures under
// `tag` and fails the calling test on NaN pixels, non-finite stats or bad nodes.
Outcome renderAndCompare(const std::filesystem::path& forest, const std::vector<std::filesystem::path>& inputs,
                         const CompareView& v, const std::string& tag);

// The same with the hard cases' usual 256x192 view at 1 px.
inline Outcome renderAndCompare(const std::filesystem::path& forest, const std::vector<std::filesystem::path>& inputs,
                                double azimuth, double elevation, double distance, const std::string& tag) {
  return renderAndCompare(forest, inputs, CompareView{azimuth, elevation, distance}, tag);
}

inline std::uint64_t voxels(const Outcome& o) {
  return o.stats.refine.prims[0] + o.stats.refine.prims[1] + o.stats.refine.prims[2];
}

}  // namespace fv::test
