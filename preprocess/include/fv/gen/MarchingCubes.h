#pragma once
// Marching cubes (Lorensen & Cline 1987) over a field sampled one z-slice at a time,
// so memory is two slices however large the grid. The case table is derived at
// start-up rather than typed in: on each cube face, every run of inside corners is
// cut off by one segment (the same choice on both cubes sharing the face, so the
// surface is watertight), and the segments chain into loops that are fanned.
// Inside means value < 0; triangles face the positive side.

#include <fv/gen/MeshBuilder.h>

#include <glm/vec3.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

namespace fv {

struct McCase {
  std::vector<std::uint8_t> edges;  // triangles as triples of cube edge ids (0..11)
};

// Cube corner c sits at (c & 1, c >> 1 & 1, c >> 2 & 1); edge e joins the two corners
// mcEdgeCorners()[e].
const std::array<std::array<std::uint8_t, 2>, 12>& mcEdgeCorners();
const std::array<McCase, 256>& mcCaseTable();

struct McGrid {
  int nx = 2, ny = 2, nz = 2;  // samples per axis (cells: one fewer)
  glm::dvec3 origin{0.0};      // position of sample (0, 0, 0)
  double spacing = 1.0;        // distance between samples
};

// Fills values[j * nx + i] with the field at sample (i, j, k).
using McSliceFn = std::function<void(int k, float* values)>;
// Creates the output vertex at a surface point and returns its index.
using McVertexFn = std::function<std::uint64_t(const glm::dvec3& p)>;

// Triangles each x column of cells would produce (size nx - 1), nothing emitted.
std::vector<std::uint64_t> mcCountPerColumn(const McGrid& grid, const McSliceFn& slice);
// Emits the surface of the cells with x index < xCells into `out`, then from column
// xCells as many whole cells as fit in `extraFaces` more triangles (exact counts).
void mcExtract(const McGrid& grid, int xCells, std::uint64_t extraFaces, const McSliceFn& slice,
               const McVertexFn& vertex, MeshBuilder& out);

}  // namespace fv
