#include <fv/stage/PolygonTriangulator.h>

#include <glm/common.hpp>

#include <cmath>

namespace fv {

const std::vector<std::array<std::uint32_t, 3>>& PolygonTriangulator::triangulate(const glm::dvec3* corners, std::size_t n) {
  mTriangles.clear();
  const auto fan = [&](const std::vector<std::uint32_t>& ring) {
    for (std::size_t k = 1; k + 1 < ring.size(); ++k) mTriangles.push_back({ring[0], ring[k], ring[k + 1]});
  };
  mRing.resize(n);
  for (std::size_t i = 0; i < n; ++i) mRing[i] = static_cast<std::uint32_t>(i);
  if (n == 3 || n > kMaxEarClip) {
    fan(mRing);
    return mTriangles;
  }
  glm::dvec3 normal(0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3 a = corners[i], b = corners[(i + 1) % n];
    normal += glm::dvec3((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y));
  }
  const glm::dvec3 mag = glm::abs(normal);
  const int axis = mag.x >= mag.y && mag.x >= mag.z ? 0 : (mag.y >= mag.z ? 1 : 2);
  if (!(mag[axis] > 0.0) || !std::isfinite(mag[axis])) {
    fan(mRing);
    return mTriangles;
  }
  // The plane's two other axes, in the order that keeps the polygon's turn.
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  const double sign = normal[axis] > 0.0 ? 1.0 : -1.0;
  mFlat.resize(n);
  for (std::size_t i = 0; i < n; ++i) mFlat[i] = {corners[i][u], corners[i][v] * sign};
  const auto cross = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    const glm::dvec2 ab = mFlat[b] - mFlat[a], ac = mFlat[c] - mFlat[a];
    return ab.x * ac.y - ab.y * ac.x;
  };
  while (mRing.size() > 3) {
    const std::size_t m = mRing.size();
    bool clipped = false;
    for (std::size_t j = 0; j < m && !clipped; ++j) {
      const std::uint32_t a = mRing[(j + m - 1) % m], b = mRing[j], c = mRing[(j + 1) % m];
      if (!(cross(a, b, c) > 0.0)) continue;  // reflex or flat: no ear
      bool empty = true;
      for (const std::uint32_t q : mRing) {
        if (q == a || q == b || q == c || mFlat[q] == mFlat[a] || mFlat[q] == mFlat[b] || mFlat[q] == mFlat[c]) continue;
        if (cross(a, b, q) >= 0.0 && cross(b, c, q) >= 0.0 && cross(c, a, q) >= 0.0) {
          empty = false;
          break;
        }
      }
      if (!empty) continue;
      mTriangles.push_back({a, b, c});
      mRing.erase(mRing.begin() + static_cast<std::ptrdiff_t>(j));
      clipped = true;
    }
    if (!clipped) break;
  }
  fan(mRing);
  return mTriangles;
}

}  // namespace fv
