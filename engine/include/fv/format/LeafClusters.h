#pragma once
// A leaf's triangles in clusters: consecutive runs of its index stream, each with
// the box of its vertices on the tree's leaf grid. The renderer culls whole
// clusters its depth buffer hides: an 8K-triangle leaf drawn because part of it
// shows keeps the rest off the (on llvmpipe single-threaded) vertex stage.
//
// The builder orders a leaf's triangles in compact clusters of kLeafClusterTriangles
// (fv/build/ClusterOrder.h), each stripified on its own, so cutting the stream
// every kLeafClusterTriangles (lists) or at the first restart past it (strips) finds
// them again; older forests, in vertex-cache order only, get runs that are less
// compact. A long strip is cut inside at an even triangle so the winding (and so
// front and back faces) stays what the whole strip gives.

#include <fv/format/PayloadCodec.h>

#include <cstdint>
#include <memory>
#include <vector>

namespace fv {

// 32: on the isosurface 10M's framing view at 1 px the end-of-frame test finds 59%
// of the cut's leaf triangles hidden with 32, 49-55% with 64, 49% with 128 (and 35%
// with 256 before its rectangle lost a pixel of margin), each forest built for its
// size. Each halving doubles the tests: 226K clusters take 11.5 ms on 2 cores,
// against 6.5 ms for 64; on llvmpipe the frame is still faster (414-428 against
// 465-484 ms), as it would not be on a GPU that draws 3M triangles in a few ms.
// 16, tried later (the framing orbit at 30 fps): 11% fewer triangles drawn on the
// isosurface 10M, the test 6.8 -> 12.5 ms, the frame 241 -> 235 ms; nothing on the 1M.
inline constexpr std::uint32_t kLeafClusterTriangles = 32;

struct LeafCluster {
  std::uint32_t firstIndex = 0;  // into the leaf's index stream
  std::uint32_t indexCount = 0;  // a list: whole triangles; a strip: whole strips, or a strip cut at an even triangle
  std::uint32_t triangles = 0;   // triangles those indices describe
  std::uint32_t lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // grid box of its vertices (LeafGrid.h), inclusive
};

// Clusters of about `triangles` triangles (a strip cluster may run to the end of
// the strip that reaches it, up to twice that) covering every triangle of a
// validated leaf exactly once, in stream order. Empty for a leaf without triangles.
std::vector<LeafCluster> leafClusters(const LeafView& leaf, std::uint32_t triangles = kLeafClusterTriangles);

// Shared between the RAM and GPU caches' copies of a node and the renderer's
// end-of-frame test, which must not keep a node's GPU block for it.
using LeafClusterList = std::shared_ptr<const std::vector<LeafCluster>>;

}  // namespace fv
