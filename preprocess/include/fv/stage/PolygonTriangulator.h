#pragma once
// A polygon face's triangles, as indices of its corners: ear-clipped in the plane of
// its Newell normal, so a concave polygon is covered once and faces one way (a fan
// from a corner beside a reflex one folds over itself); fanned when it has more
// than kMaxEarClip corners (ear clipping is quadratic), or when no ear is left (it
// crosses itself). The OBJ and OFF readers' polygons.

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace fv {

class PolygonTriangulator {
 public:
  static constexpr std::size_t kMaxEarClip = 256;

  // The triangles of the polygon of `n` corners at `corners` (n >= 3), valid until
  // the next call.
  const std::vector<std::array<std::uint32_t, 3>>& triangulate(const glm::dvec3* corners, std::size_t n);

 private:
  std::vector<std::uint32_t> mRing;
  std::vector<glm::dvec2> mFlat;
  std::vector<std::array<std::uint32_t, 3>> mTriangles;
};

}  // namespace fv
