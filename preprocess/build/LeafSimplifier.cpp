#include <fv/build/LeafSimplifier.h>

#include <fv/format/LeafClusters.h>
#include <fv/format/LeafGrid.h>

#include <meshoptimizer.h>

namespace fv {

void addLeafLevels(LeafData& leaf, const std::vector<std::uint32_t>& list) {
  const std::size_t triangles = list.size() / 3;
  if (triangles < 2 * kLeafClusterTriangles || leaf.positions.empty()) return;
  std::vector<float> pos(leaf.positions.size() * 3);
  for (std::size_t v = 0; v < leaf.positions.size(); ++v) {
    const glm::uvec3 g = unpackLeafGrid(leaf.positions[v]);
    for (int a = 0; a < 3; ++a) pos[v * 3 + a] = static_cast<float>(g[a]);
  }
  const float scale = meshopt_simplifyScale(pos.data(), leaf.positions.size(), 12);
  std::vector<std::uint32_t> level(list.size());
  std::size_t previous = triangles;
  for (int l = 0; l < kMaxLeafLods; ++l) {
    const std::size_t target = (triangles >> (l + 1)) * 3;
    if (target < 3 * kLeafClusterTriangles) break;
    float error = 0.0f;
    // Each level from the leaf itself (its quadrics, not a level's), so errors do
    // not pile up. The bound is loose, a tenth of the leaf: the renderer decides by
    // the error reached.
    const std::size_t n = meshopt_simplify(level.data(), list.data(), list.size(), pos.data(), leaf.positions.size(), 12,
                                           target, 0.1f, meshopt_SimplifyLockBorder, &error);
    if (n == 0 || n / 3 * 4 > previous * 3) break;
    leaf.lodIndices.insert(leaf.lodIndices.end(), level.begin(), level.begin() + static_cast<std::ptrdiff_t>(n));
    leaf.lodIndexCount[l] = static_cast<std::uint32_t>(n);
    leaf.lodError[l] = error * scale;
    leaf.lodCount = static_cast<std::uint32_t>(l + 1);
    previous = n / 3;
  }
}

}  // namespace fv
