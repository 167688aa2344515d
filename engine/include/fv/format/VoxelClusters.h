#pragma once
// An inner node's voxels in clusters: consecutive runs of each class's streams,
// each with the box of its voxel positions (the node's 16-bit quantized frame).
// The renderer culls whole clusters its depth buffer hides, as it does a leaf's
// triangle clusters (LeafClusters.h): a voxel node drawn because part of it shows
// keeps its folds' hidden voxels out of the splat pass.
//
// The builder writes each class's voxels in Morton order of their cells
// (InnerNodeBuilder), so consecutive runs are compact blocks and need no
// reordering here.

#include <fv/format/PayloadCodec.h>

#include <cstdint>
#include <memory>
#include <vector>

namespace fv {

// 32: on the isosurface 10M's framing view at 2 px (0.65M voxels in the cut) the
// end-of-frame test found 3.6% of the voxels hidden in clusters of 256, 12% in 64,
// 19% in 32 and 27% in 16; but each run the splat pass is given starts a 64-voxel
// workgroup, and with 16 the frame took 265 ms against 190-193 ms.
inline constexpr std::uint32_t kVoxelClusterVoxels = 32;

struct VoxelCluster {
  std::uint32_t cls = 0;    // 0 K1a, 1 K1b, 2 K2
  std::uint32_t first = 0;  // first voxel of the class's streams
  std::uint32_t count = 0;
  std::uint16_t lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // quantized positions' box, inclusive
};

// Clusters of `voxels` voxels (the last of each class may be shorter) covering
// every voxel of a validated inner payload exactly once, class after class, each in
// stream order. `payload` is the bytes `view` was validated from.
std::vector<VoxelCluster> voxelClusters(const std::uint8_t* payload, const InnerView& view,
                                        std::uint32_t voxels = kVoxelClusterVoxels);

// Shared like LeafClusterList.
using VoxelClusterList = std::shared_ptr<const std::vector<VoxelCluster>>;

}  // namespace fv
