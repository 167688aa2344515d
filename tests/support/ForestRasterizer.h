#pragma once
#include <string>
// A small CPU renderer of a forest, independent of GL: for looking at what fv-build
// wrote and for tests of the builder. Inner nodes are drawn as square splats of
// their projected voxel size, shaded with the voxel shaders; leaves as triangles
// with a z-buffer. The cut is chosen by a pixel tolerance or a fixed level.

#include <fv/format/ForestFiles.h>
#include <fv/image/Image.h>
#include <fv/render/Shading.h>
#include <fv/render/View.h>

#include <cstdint>

namespace fv {

struct RasterOptions {
  double tolerancePx = 1.0;  // stop refining where the projected voxel is this small
  int level = -1;            // >= 0: draw the nodes of this level (and leaves above it)
  bool classColors = false;  // red K2, yellow K1, white triangles (paper Fig. 5)
  int onlyClass = -1;        // >= 0: draw only voxels of this class (debugging)
};

struct RasterStats {
  std::uint64_t voxels = 0, triangles = 0, nodes = 0;
  std::uint64_t badNodes = 0;  // of the cut, left out: their payload did not read or check
  std::string firstBad;        // what was wrong with the first of them
};

Image rasterizeForest(const LocalForest& forest, const View& view, const Lighting& lighting, const RasterOptions& o,
                      RasterStats* stats = nullptr);

}  // namespace fv
