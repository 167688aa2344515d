#pragma once
// Leaf payloads (paper §4.2): every original triangle of the leaf, clipped to the
// leaf's cell, its vertices quantized on the tree's grid (LeafGrid.h), connectivity
// rebuilt by hashing position + normal + colour, ordered for the vertex cache
// (meshoptimizer), and stored as one strip with restarts when that is smaller; with
// coarser levels of it as lists after (LeafSimplifier.h).

#include <fv/build/Aabb.h>
#include <fv/format/PayloadCodec.h>
#include <fv/stage/StagedSoup.h>

#include <cstdint>
#include <vector>

namespace fv {

struct LeafInput {
  const std::vector<StagedTriangle>* triangles;  // the chunk
  glm::dvec3 toTree;                             // add to a staged position to make it tree-relative
  double quantStep;                              // the tree's grid step
  bool allowStrips = true;
  bool levels = true;  // coarser levels (LeafSimplifier.h)
};

struct LeafResult {
  LeafData data;
  Aabb bounds;               // tight bounds of the quantized vertices (tree-relative)
  std::uint64_t clippedTriangles = 0;  // triangles after clipping, before weld/degenerate removal
};

LeafResult buildLeaf(const LeafInput& in, const std::uint32_t* triangleIds, std::size_t count, const Aabb& cell);

}  // namespace fv
