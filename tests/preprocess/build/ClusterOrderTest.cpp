#include <fv/build/ClusterOrder.h>

#include <fv/format/LeafGrid.h>

#include <glm/common.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>

namespace {

// A 100 × 100 grid of vertices on a wavy sheet, two triangles a cell, shuffled.
struct Sheet {
  std::vector<std::uint64_t> positions;
  std::vector<std::uint32_t> indices;
};

Sheet shuffledSheet() {
  Sheet s;
  const int n = 100;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      s.positions.push_back(std::uint64_t(x * 1000) | (std::uint64_t(y * 1000) << 21) |
                            (std::uint64_t(50000 + ((x * 7 + y * 3) % 13) * 100) << 42));
  std::vector<std::array<std::uint32_t, 3>> tris;
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const std::uint32_t a = y * n + x, b = a + 1, c = a + n, d = c + 1;
      tris.push_back({a, b, d});
      tris.push_back({a, d, c});
    }
  std::shuffle(tris.begin(), tris.end(), std::mt19937(3));
  for (const auto& t : tris) s.indices.insert(s.indices.end(), t.begin(), t.end());
  return s;
}

// Sum over clusters of their boxes' areas in the sheet's plane.
double boxAreas(const Sheet& s, const std::vector<std::size_t>& starts) {
  double sum = 0.0;
  for (std::size_t c = 0; c + 1 < starts.size(); ++c) {
    glm::uvec3 lo(fv::kLeafGridMax), hi(0);
    for (std::size_t i = starts[c]; i < starts[c + 1]; ++i) {
      lo = glm::min(lo, fv::unpackLeafGrid(s.positions[s.indices[i]]));
      hi = glm::max(hi, fv::unpackLeafGrid(s.positions[s.indices[i]]));
    }
    sum += double(hi.x - lo.x) * double(hi.y - lo.y);
  }
  return sum;
}

std::vector<std::array<std::uint32_t, 3>> sortedTriangles(const std::vector<std::uint32_t>& idx) {
  std::vector<std::array<std::uint32_t, 3>> t;
  for (std::size_t i = 0; i + 2 < idx.size(); i += 3) t.push_back({idx[i], idx[i + 1], idx[i + 2]});
  std::sort(t.begin(), t.end());
  return t;
}

}  // namespace

TEST(ClusterOrder, ClustersHoldExactlySizeTrianglesButTheLastAndAreCompact) {
  Sheet s = shuffledSheet();
  const Sheet before = s;
  const std::uint32_t size = 128;
  std::vector<std::size_t> streamOrder;
  for (std::size_t i = 0; i < s.indices.size(); i += 3 * size) streamOrder.push_back(i);
  streamOrder.push_back(s.indices.size());

  const std::vector<std::size_t> starts = fv::orderInClusters(s.indices, s.positions, size);
  ASSERT_EQ(starts.size(), streamOrder.size());
  for (std::size_t c = 0; c + 2 < starts.size(); ++c) EXPECT_EQ(starts[c + 1] - starts[c], 3u * size) << c;
  EXPECT_EQ(starts.back(), s.indices.size());
  // The same triangles, each with its winding (its indices in their order).
  EXPECT_EQ(sortedTriangles(s.indices), sortedTriangles(before.indices));
  // 128 triangles of a 99 × 99-cell sheet are ~8 × 8 cells; shuffled runs span it all.
  const double ordered = boxAreas(s, starts), shuffled = boxAreas(before, streamOrder);
  std::printf("cluster box area: ordered %.3g, shuffled %.3g\n", ordered, shuffled);
  EXPECT_LT(ordered * 20, shuffled);
}

TEST(ClusterOrder, FewerTrianglesThanAClusterStayOneCluster) {
  Sheet s;
  s.positions = {0, 1, 2};
  s.indices = {0, 1, 2};
  const auto starts = fv::orderInClusters(s.indices, s.positions, 128);
  EXPECT_EQ(starts, (std::vector<std::size_t>{0, 3}));
  s.indices.clear();
  EXPECT_EQ(fv::orderInClusters(s.indices, s.positions, 128), (std::vector<std::size_t>{0}));
}
