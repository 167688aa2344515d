#include <fv/build/ClusterOrder.h>

#include <fv/format/LeafGrid.h>

#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <utility>

namespace fv {

std::vector<std::size_t> orderInClusters(std::vector<std::uint32_t>& indices, const std::vector<std::uint64_t>& positions,
                                         std::uint32_t size) {
  const std::size_t triangles = indices.size() / 3;
  const std::size_t k = std::max<std::uint32_t>(1, size);
  std::vector<glm::vec3> centroid(triangles);
  for (std::size_t t = 0; t < triangles; ++t)
    centroid[t] = (glm::vec3(unpackLeafGrid(positions[indices[3 * t]])) + glm::vec3(unpackLeafGrid(positions[indices[3 * t + 1]])) +
                   glm::vec3(unpackLeafGrid(positions[indices[3 * t + 2]])));
  std::vector<std::uint32_t> order(triangles);
  for (std::size_t t = 0; t < triangles; ++t) order[t] = static_cast<std::uint32_t>(t);

  std::vector<std::size_t> starts;
  std::vector<std::pair<std::size_t, std::size_t>> stack{{0, triangles}};
  // Depth first, right half pushed first: clusters come out in order, and the one
  // cluster short of `size` (the remainder, always in the right half) comes last.
  while (!stack.empty()) {
    const auto [b, e] = stack.back();
    stack.pop_back();
    if (e - b <= k) {
      if (e > b) starts.push_back(b * 3);
      continue;
    }
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (std::size_t i = b; i < e; ++i) {
      lo = glm::min(lo, centroid[order[i]]);
      hi = glm::max(hi, centroid[order[i]]);
    }
    const glm::vec3 ext = hi - lo;
    const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
    const std::size_t left = std::max<std::size_t>(1, (e - b) / 2 / k) * k;
    std::nth_element(order.begin() + b, order.begin() + b + left, order.begin() + e,
                     [&](std::uint32_t a, std::uint32_t c) { return centroid[a][axis] < centroid[c][axis]; });
    stack.push_back({b + left, e});
    stack.push_back({b, b + left});
  }
  std::vector<std::uint32_t> out(triangles * 3);
  for (std::size_t t = 0; t < triangles; ++t)
    for (int c = 0; c < 3; ++c) out[3 * t + c] = indices[3 * order[t] + c];
  indices.swap(out);
  starts.push_back(triangles * 3);
  return starts;
}

}  // namespace fv
