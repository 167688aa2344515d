#include <fv/build/LeafSimplifier.h>

#include <fv/format/Checksum.h>
#include <fv/format/LeafGrid.h>
#include <fv/format/PayloadCodec.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <utility>

namespace {

// An n × n-vertex bumpy sheet, two triangles a cell, as a leaf (list indices). Its
// right half has another colour: the column where the halves meet is welded twice
// (position + normal + colour, as the builder welds), a seam that runs into the
// border, as the builder's leaves have where colours or creases meet their cell.
fv::LeafData bumpySheet(std::vector<std::uint32_t>* list, int n = 64) {
  fv::LeafData leaf;
  const int half = n / 2;
  auto add = [&](int x, int y, std::uint32_t color) {
    const double z = 40000.0 + 300.0 * std::sin(x * 0.31) * std::cos(y * 0.23);
    leaf.positions.push_back(std::uint64_t(x * 1000) | (std::uint64_t(y * 1000) << 21) | (std::uint64_t(z) << 42));
    leaf.normals.push_back(0);
    leaf.colors.push_back(color);
  };
  // Columns 0..half in the left colour, then half..n-1 again in the right one.
  const int left = half + 1;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < left; ++x) add(x, y, 0xFFFFFFFFu);
  for (int y = 0; y < n; ++y)
    for (int x = half; x < n; ++x) add(x, y, 0xFF0000FFu);
  const std::uint32_t right0 = static_cast<std::uint32_t>(left * n), rightW = static_cast<std::uint32_t>(n - half);
  auto id = [&](int x, int y, bool rightSide) {
    return rightSide ? right0 + static_cast<std::uint32_t>(y) * rightW + static_cast<std::uint32_t>(x - half)
                     : static_cast<std::uint32_t>(y * left + x);
  };
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const bool r = x >= half;
      const std::uint32_t a = id(x, y, r), b = id(x + 1, y, r), c = id(x, y + 1, r), d = id(x + 1, y + 1, r);
      list->insert(list->end(), {a, b, d, a, d, c});
    }
  leaf.triangles = static_cast<std::uint32_t>(list->size() / 3);
  return leaf;
}

// Edges used by one triangle only, by position (the seam's two copies are one): the
// leaf's border, where it was clipped to its cell and meets its neighbour.
std::set<std::pair<std::uint64_t, std::uint64_t>> borderEdges(const fv::LeafData& leaf, const std::uint32_t* idx,
                                                               std::size_t count) {
  std::map<std::pair<std::uint64_t, std::uint64_t>, int> uses;
  for (std::size_t t = 0; t + 2 < count; t += 3)
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t a = leaf.positions[idx[t + k]], b = leaf.positions[idx[t + (k + 1) % 3]];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  std::set<std::pair<std::uint64_t, std::uint64_t>> out;
  for (const auto& [e, n] : uses)
    if (n == 1) out.insert(e);
  return out;
}

}  // namespace

TEST(LeafSimplifier, LevelsHalveTheTrianglesAndKeepTheBorderSoNeighboursMeet) {
  std::vector<std::uint32_t> list;
  fv::LeafData leaf = bumpySheet(&list);
  fv::addLeafLevels(leaf, list);
  ASSERT_EQ(leaf.lodCount, 3u);
  const auto border = borderEdges(leaf, list.data(), list.size());
  ASSERT_EQ(border.size(), 4u * 63u) << "the sheet's outline, not the seam";
  std::size_t at = 0, previous = leaf.triangles;
  float previousError = 0.0f;
  for (std::uint32_t l = 0; l < leaf.lodCount; ++l) {
    const std::uint32_t n = leaf.lodIndexCount[l];
    ASSERT_EQ(n % 3, 0u);
    const std::size_t triangles = n / 3;
    std::printf("level %u: %zu of %u triangles, error %.1f grid steps\n", l + 1, triangles, leaf.triangles, leaf.lodError[l]);
    EXPECT_LE(triangles, previous * 3 / 4) << "level " << l + 1;
    EXPECT_GE(triangles, (leaf.triangles >> (l + 1)) / 2) << "level " << l + 1 << " went far past its target";
    // Deviation grows with coarseness, and stays far under the bumps' 300 steps at half.
    EXPECT_GE(leaf.lodError[l], previousError);
    if (l == 0) {
      EXPECT_LT(leaf.lodError[l], 300.0f);
    }
    for (std::size_t k = at; k < at + n; ++k) ASSERT_LT(leaf.lodIndices[k], leaf.positions.size());
    // The same border, edge for edge: a neighbour at another level meets it.
    EXPECT_EQ(borderEdges(leaf, leaf.lodIndices.data() + at, n), border) << "level " << l + 1;
    at += n;
    previous = triangles;
    previousError = leaf.lodError[l];
  }
  EXPECT_EQ(at, leaf.lodIndices.size());
}

TEST(LeafSimplifier, SmallLeavesGetNoLevels) {
  std::vector<std::uint32_t> list;
  fv::LeafData leaf = bumpySheet(&list);
  list.resize(3 * 40);  // under two clusters
  fv::addLeafLevels(leaf, list);
  EXPECT_EQ(leaf.lodCount, 0u);
  EXPECT_TRUE(leaf.lodIndices.empty());
}

// The levels travel in the payload after the leaf's own indices; the record says
// how many, and the checks refuse a payload whose levels do not add up.
class LeafLevelsPayload : public testing::TestWithParam<int> {};

// 64 × 64 vertices: 16-bit indices; 260 × 260: over 65535 vertices, 32-bit.
INSTANTIATE_TEST_SUITE_P(IndexWidths, LeafLevelsPayload, testing::Values(64, 260));

TEST_P(LeafLevelsPayload, RoundTripsAndBadCountsAreRefused) {
  std::vector<std::uint32_t> list;
  fv::LeafData leaf = bumpySheet(&list, GetParam());
  fv::addLeafLevels(leaf, list);
  leaf.indices = list;
  std::uint16_t flags = 0;
  const std::vector<std::uint8_t> bytes = fv::encodeLeaf(leaf, &flags);
  fv::NodeRecord r{};
  fv::setLeafCounts(r, leaf, flags);
  r.payloadBytes = static_cast<std::uint32_t>(bytes.size());
  r.payloadCrc = fv::crc32c(bytes.data(), bytes.size());
  fv::LeafView v;
  ASSERT_EQ(fv::validateLeafPayload(r, bytes.data(), bytes.size(), &v), "");
  ASSERT_EQ(v.index32, leaf.positions.size() > 65535);
  ASSERT_GT(v.lodCount, 0u);
  ASSERT_EQ(v.lodCount, leaf.lodCount);
  const std::size_t indexBytes = v.index32 ? 4 : 2;
  auto indexAt = [&](const std::vector<std::uint8_t>& b, std::size_t k) {
    std::uint32_t x = 0;
    std::memcpy(&x, b.data() + v.indicesOffset + k * indexBytes, indexBytes);
    return x;
  };
  std::uint32_t at = r.indexCount;
  for (std::uint32_t l = 0; l < v.lodCount; ++l) {
    EXPECT_EQ(v.lodFirstIndex[l], at);
    EXPECT_EQ(v.lodIndexCount[l], leaf.lodIndexCount[l]);
    EXPECT_EQ(v.lodError[l], leaf.lodError[l]);
    for (std::uint32_t k = 0; k < v.lodIndexCount[l]; ++k)
      ASSERT_EQ(indexAt(bytes, at + k), leaf.lodIndices[at - r.indexCount + k]) << "level " << l + 1 << " index " << k;
    at += v.lodIndexCount[l];
  }
  fv::NodeRecord bad = r;
  bad.lodIndexCount[0] += 3;
  EXPECT_NE(fv::validateLeafPayload(bad, bytes.data(), bytes.size(), nullptr), "");
  if (v.lodCount == 3) {
    bad = r;
    bad.lodIndexCount[1] = 0;
    EXPECT_NE(fv::validateLeafPayload(bad, bytes.data(), bytes.size(), nullptr), "") << "a gap between levels";
  }
  bad = r;
  bad.lodError[v.lodCount - 1] = -1.0f;
  EXPECT_NE(fv::validateLeafPayload(bad, bytes.data(), bytes.size(), nullptr), "");
  // A level naming a vertex the leaf does not have (or a strip restart).
  std::vector<std::uint8_t> corrupt = bytes;
  const std::uint32_t far = v.index32 ? 0xFFFFFFFFu : 0xFFFFu;
  std::memcpy(corrupt.data() + v.indicesOffset + std::size_t(v.lodFirstIndex[0]) * indexBytes, &far, indexBytes);
  bad = r;
  bad.payloadCrc = fv::crc32c(corrupt.data(), corrupt.size());
  EXPECT_NE(fv::validateLeafPayload(bad, corrupt.data(), corrupt.size(), nullptr), "");
}
