#pragma once
// Clips a triangle, with its normals and colours, to an axis-aligned cell
// (Sutherland–Hodgman, one plane at a time). Crack-free by construction: a point
// where the triangle's boundary crosses a plane is always computed from the
// original edge's endpoints (tracked through earlier clips), in a canonical order
// (lexicographically smaller first), with its coordinate on the plane's axis set to
// the plane exactly. Two cells on either side of a split therefore produce
// bit-identical points there, whatever other planes each was clipped by first.

#include <fv/build/Aabb.h>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include <cstdint>
#include <vector>

namespace fv {

struct ClipVertex {
  glm::dvec3 p;
  glm::vec3 n;       // unit normal (renormalized after interpolation)
  glm::vec4 c;       // colour, 0..255 per channel
  int vertex = -1;   // 0..2 if this is an original vertex
  int edge = -1;     // 0..2 if it lies on original edge (v[e], v[e+1 mod 3])
};

// Replaces `poly` (initialised with the three original vertices, vertex = 0, 1, 2)
// by its part inside `cell`; planes at +-infinity are skipped. `scratch` is reused
// storage. Returns false when less than a polygon is left.
bool clipToCell(const ClipVertex original[3], const Aabb& cell, std::vector<ClipVertex>& poly,
                std::vector<ClipVertex>& scratch);

// Bounds of a triangle's part inside `cell` (empty box when it does not enter it).
Aabb clippedBounds(const glm::dvec3 tri[3], const Aabb& cell);

}  // namespace fv
