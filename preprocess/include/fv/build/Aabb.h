#pragma once
// Axis-aligned boxes in double precision (the builder's coordinates are relative to a
// tree origin, but splits and clips are done in double so siblings agree bit for bit).

#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include <limits>

namespace fv {

struct Aabb {
  glm::dvec3 lo{std::numeric_limits<double>::max()};
  glm::dvec3 hi{std::numeric_limits<double>::lowest()};

  bool empty() const { return !(lo.x <= hi.x && lo.y <= hi.y && lo.z <= hi.z); }
  void grow(const glm::dvec3& p) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  void grow(const Aabb& b) {
    if (b.empty()) return;
    lo = glm::min(lo, b.lo);
    hi = glm::max(hi, b.hi);
  }
  glm::dvec3 extent() const { return empty() ? glm::dvec3(0.0) : hi - lo; }
  glm::dvec3 center() const { return 0.5 * (lo + hi); }
  double halfArea() const {
    const glm::dvec3 e = extent();
    return e.x * e.y + e.y * e.z + e.z * e.x;
  }
  int longestAxis() const {
    const glm::dvec3 e = extent();
    return e.x >= e.y && e.x >= e.z ? 0 : (e.y >= e.z ? 1 : 2);
  }
  static Aabb intersect(const Aabb& a, const Aabb& b) {
    Aabb r;
    r.lo = glm::max(a.lo, b.lo);
    r.hi = glm::min(a.hi, b.hi);
    return r;
  }
};

}  // namespace fv
