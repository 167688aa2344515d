#pragma once
// Orders a leaf's triangles in spatial clusters of exactly `size` triangles (all
// but the last), each compact: recursive bisection of the triangle centroids along
// the longest side of their box, always cutting at a multiple of `size`. The
// runtime cuts a leaf's index stream into clusters of that size
// (fv/format/LeafClusters.h) and culls the hidden ones by their boxes, which are
// only as tight as the clusters are compact; the vertex-cache order alone
// (meshopt_optimizeVertexCache) wanders, and its 256-triangle runs hid ~2× less.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace fv {

// `indices`: a triangle list; `positions`: packed leaf-grid positions
// (fv/format/LeafGrid.h). Reorders the triangles in place; returns where each
// cluster starts, in indices, and the list's end last.
std::vector<std::size_t> orderInClusters(std::vector<std::uint32_t>& indices, const std::vector<std::uint64_t>& positions,
                                         std::uint32_t size);

}  // namespace fv
