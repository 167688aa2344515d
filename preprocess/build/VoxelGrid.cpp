#include <fv/build/VoxelGrid.h>

#include <algorithm>
#include <cmath>

namespace fv {

namespace {
std::uint64_t countFor(const glm::dvec3& e, double s) {
  std::uint64_t c = 1;
  for (int a = 0; a < 3; ++a) c *= static_cast<std::uint64_t>(std::max(1.0, std::ceil(e[a] / s)));
  return c;
}
}  // namespace

VoxelGrid VoxelGrid::fit(const Aabb& box, std::uint32_t target) {
  VoxelGrid g;
  g.origin = box.lo;
  const glm::dvec3 e = glm::max(box.extent(), glm::dvec3(0.0));
  const double longest = std::max({e.x, e.y, e.z});
  if (!(longest > 0.0) || target <= 1) {
    g.side = longest > 0.0 ? longest : 1e-30;
    return g;
  }
  // The count falls as the side grows: bisect for the smallest side within budget.
  double lo = longest / double(target), hi = longest;  // a line of target cubes at the finest
  if (countFor(e, lo) <= target) hi = lo;
  for (int it = 0; it < 64 && hi - lo > 1e-12 * longest; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (countFor(e, mid) <= target) hi = mid;
    else lo = mid;
  }
  g.side = hi;
  for (int a = 0; a < 3; ++a) g.n[a] = static_cast<int>(std::max(1.0, std::ceil(e[a] / g.side)));
  return g;
}

glm::ivec3 VoxelGrid::cellOf(const glm::dvec3& p) const {
  glm::ivec3 c;
  for (int a = 0; a < 3; ++a) c[a] = std::clamp(static_cast<int>(std::floor((p[a] - origin[a]) / side)), 0, n[a] - 1);
  return c;
}

}  // namespace fv
