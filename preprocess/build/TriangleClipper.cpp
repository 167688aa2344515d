#include <fv/build/TriangleClipper.h>

#include <glm/geometric.hpp>

#include <cmath>

namespace fv {
namespace {

bool lexLess(const glm::dvec3& a, const glm::dvec3& b) {
  if (a.x != b.x) return a.x < b.x;
  if (a.y != b.y) return a.y < b.y;
  return a.z < b.z;
}

// The original edge both u and w lie on, or -1.
int commonEdge(const ClipVertex& u, const ClipVertex& w) {
  auto onEdge = [](const ClipVertex& v, int e) {
    return v.edge == e || v.vertex == e || v.vertex == (e + 1) % 3;
  };
  for (int e = 0; e < 3; ++e)
    if (onEdge(u, e) && onEdge(w, e)) return e;
  return -1;
}

ClipVertex crossing(const ClipVertex& a0, const ClipVertex& b0, int axis, double value) {
  const bool swap = lexLess(b0.p, a0.p);
  const ClipVertex& a = swap ? b0 : a0;
  const ClipVertex& b = swap ? a0 : b0;
  const double t = (value - a.p[axis]) / (b.p[axis] - a.p[axis]);
  ClipVertex r;
  r.p = a.p + t * (b.p - a.p);
  r.p[axis] = value;
  const float tf = static_cast<float>(t);
  const glm::vec3 n = a.n + tf * (b.n - a.n);
  const float l = glm::length(n);
  r.n = l > 1e-20f ? n / l : a.n;
  r.c = a.c + tf * (b.c - a.c);
  return r;
}

// Keeps the part with sign * (coord - value) <= 0.
void clipPlane(const ClipVertex original[3], const std::vector<ClipVertex>& in, std::vector<ClipVertex>& out, int axis,
               double value, double sign) {
  out.clear();
  const std::size_t n = in.size();
  for (std::size_t i = 0; i < n; ++i) {
    const ClipVertex& a = in[i];
    const ClipVertex& b = in[(i + 1) % n];
    const double da = sign * (a.p[axis] - value), db = sign * (b.p[axis] - value);
    const bool ina = da <= 0.0, inb = db <= 0.0;
    if (ina) out.push_back(a);
    if (ina != inb && da != 0.0 && db != 0.0) {
      const int e = commonEdge(a, b);
      // On an original edge: from its original endpoints, so every cell agrees.
      ClipVertex x = e >= 0 ? crossing(original[e], original[(e + 1) % 3], axis, value) : crossing(a, b, axis, value);
      x.vertex = -1;
      x.edge = e;
      out.push_back(x);
    }
  }
}

void clipPlaneBounds(const std::vector<glm::dvec3>& in, std::vector<glm::dvec3>& out, int axis, double value,
                     double sign) {
  out.clear();
  const std::size_t n = in.size();
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3& a = in[i];
    const glm::dvec3& b = in[(i + 1) % n];
    const double da = sign * (a[axis] - value), db = sign * (b[axis] - value);
    if (da <= 0.0) out.push_back(a);
    if ((da <= 0.0) != (db <= 0.0) && da != 0.0 && db != 0.0) {
      glm::dvec3 x = a + (value - a[axis]) / (b[axis] - a[axis]) * (b - a);
      x[axis] = value;
      out.push_back(x);
    }
  }
}

}  // namespace

bool clipToCell(const ClipVertex original[3], const Aabb& cell, std::vector<ClipVertex>& poly,
                std::vector<ClipVertex>& scratch) {
  poly.assign(original, original + 3);
  for (int k = 0; k < 3; ++k) {
    poly[k].vertex = k;
    poly[k].edge = -1;
  }
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      const double v = side ? cell.hi[axis] : cell.lo[axis];
      if (!std::isfinite(v)) continue;
      clipPlane(original, poly, scratch, axis, v, side ? 1.0 : -1.0);
      poly.swap(scratch);
      if (poly.size() < 3) return false;
    }
  }
  return true;
}

Aabb clippedBounds(const glm::dvec3 tri[3], const Aabb& cell) {
  Aabb whole;
  for (int k = 0; k < 3; ++k) whole.grow(tri[k]);
  // Entirely inside: no clipping needed (the common case).
  if (whole.lo.x >= cell.lo.x && whole.lo.y >= cell.lo.y && whole.lo.z >= cell.lo.z && whole.hi.x <= cell.hi.x &&
      whole.hi.y <= cell.hi.y && whole.hi.z <= cell.hi.z)
    return whole;
  thread_local std::vector<glm::dvec3> poly, scratch;
  poly.assign(tri, tri + 3);
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const double v = side ? cell.hi[axis] : cell.lo[axis];
      if (!std::isfinite(v)) continue;
      clipPlaneBounds(poly, scratch, axis, v, side ? 1.0 : -1.0);
      poly.swap(scratch);
      if (poly.size() < 3) return Aabb{};
    }
  Aabb b;
  for (const auto& p : poly) b.grow(p);
  return b;
}

}  // namespace fv
