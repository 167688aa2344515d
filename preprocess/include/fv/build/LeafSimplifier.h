#pragma once
// Coarser levels of a leaf, for views where its triangles are far under a pixel.
// The Far Voxels cut goes from a node's voxels straight to its leaves' triangles:
// where the finest voxels still project over the tolerance (a 10M-triangle model
// at framing distance has 8K-triangle leaves under 1.5-2.5 px voxels), a leaf is
// drawn at several triangles per pixel. A level is the leaf simplified by edge
// collapse (meshopt_simplify) with its border locked: the border is where the leaf
// was clipped to its cell, so neighbouring leaves drawn at any level still meet
// without cracks. A level is only indices into the leaf's vertices, so it keeps
// their normals and colours, and it records its largest deviation from the leaf,
// which the renderer projects to pick a level (RendererOptions::leafLodError).

#include <fv/format/PayloadCodec.h>

#include <cstdint>
#include <vector>

namespace fv {

// Adds to `leaf` levels at about 1/2, 1/4 and 1/8 of its triangles, each simplified
// from `triangles` (the leaf as a list, in the order its clusters run, which a
// level keeps), coarsest last, each with its error in leaf-grid steps. A level
// that would keep over 3/4 of the one before (a leaf that is mostly border, or
// that no collapse within a tenth of its size can thin) ends the list. Leaves
// under two clusters' worth of triangles get none.
void addLeafLevels(LeafData& leaf, const std::vector<std::uint32_t>& triangles);

}  // namespace fv
