#pragma once
// The hierarchy of paper §4.1–4.2: an axis-aligned BSP of the chunk, split by the
// surface-area heuristic with spatial splits (a triangle crossing a plane goes to
// both sides, with its clipped bounds), down to leaves of about leafTris triangle
// references (a node of more than sqrt(2) leafTris is split, so leaves hold between
// 0.7 and 1.4 leafTris). The paper built a deep BSP for ray casting and took the
// coarse levels as the LOD hierarchy; here Embree's BVH does the ray casting, so the
// BSP stops where the coarse leaves are (the levels below would only be cut away).
// Empty space is never a node: bins span the tight bounds of a node's content.

#include <fv/build/Aabb.h>

#include <cstdint>
#include <functional>
#include <vector>

namespace fv {

struct BspOptions {
  std::uint32_t leafTris = 8192;
  int bins = 16;
  int maxDepth = 60;
};

struct BspNode {
  Aabb cell;                       // the region of space (bounded by split planes)
  Aabb bounds;                     // tight bounds of the geometry inside the cell
  std::uint32_t child[2] = {~0u, ~0u};
  std::uint32_t parent = ~0u;
  std::uint32_t level = 0;
  std::uint64_t path = 1;          // 1, then one bit per level (0 left, 1 right): a stable tiebreak
  std::uint64_t refs = 0;          // triangle references under this node
  std::uint32_t leafRefBegin = 0;  // leaves: range in BspTree::leafRefs
  std::uint32_t leafRefCount = 0;
  bool leaf() const { return child[0] == ~0u; }
};

struct BspTree {
  std::vector<BspNode> nodes;         // in the order of BspTree::ordered (root first)
  std::vector<std::uint32_t> leafRefs;  // triangle indices of every leaf, leaf after leaf
  std::uint32_t levels = 0;
};

// `triangle(i, out)` writes triangle i's vertices (relative to the tree origin).
// The result is ordered level by level and in Morton order of node centres within a
// level, deterministic whatever the number of threads.
BspTree buildSahBsp(std::size_t triangleCount, const std::function<void(std::size_t, glm::dvec3*)>& triangle,
                    const Aabb& rootCell, const BspOptions& options);

// 63-bit Morton code of a point inside `frame`.
std::uint64_t mortonCode(const glm::dvec3& p, const Aabb& frame);

}  // namespace fv
