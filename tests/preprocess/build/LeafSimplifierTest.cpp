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

// A 64 × 64-vertex bumpy sheet, two triangles a cell, as a leaf (list indices).
fv::LeafData bumpySheet(std::vector<std::uint32_t>* list) {
  fv::LeafData leaf;
  const int n = 64;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double z = 40000.0 + 300.0 * std::sin(x * 0.31) * std::cos(y * 0.23);
      leaf.positions.push_back(std::uint64_t(x * 1000) | (std::uint64_t(y * 1000) << 21) | (std::uint64_t(z) << 42));
      leaf.normals.push_back(0);
      leaf.colors.push_back(0xFFFFFFFFu);
    }
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const std::uint32_t a = y * n + x, b = a + 1, c = a + n, d = c + 1;
      list->insert(list->end(), {a, b, d, a, d, c});
    }
  leaf.triangles = static_cast<std::uint32_t>(list->size() / 3);
  return leaf;
}

using Edge = std::pair<std::uint32_t, std::uint32_t>;

// Edges used by one triangle only: the leaf's border (where it was clipped to its cell).
std::set<Edge> borderEdges(const std::uint32_t* idx, std::size_t count) {
  std::map<Edge, int> uses;
  for (std::size_t t = 0; t + 2 < count; t += 3)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = idx[t + k], b = idx[t + (k + 1) % 3];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  std::set<Edge> out;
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
  const std::set<Edge> border = borderEdges(list.data(), list.size());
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
    const std::set<Edge> b = borderEdges(leaf.lodIndices.data() + at, n);
    EXPECT_EQ(b, border) << "level " << l + 1;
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
TEST(LeafSimplifier, LevelsRoundTripThroughThePayloadAndBadCountsAreRefused) {
  std::vector<std::uint32_t> list;
  fv::LeafData leaf = bumpySheet(&list);
  fv::addLeafLevels(leaf, list);
  leaf.indices = list;
  std::uint16_t flags = 0;
  const std::vector<std::uint8_t> bytes = fv::encodeLeaf(leaf, &flags);
  fv::NodeRecord r{};
  r.flags = flags;
  r.vertexCount = static_cast<std::uint32_t>(leaf.positions.size());
  r.indexCount = static_cast<std::uint32_t>(leaf.indices.size());
  r.count[int(fv::PrimClass::Triangle)] = leaf.triangles;
  r.payloadBytes = static_cast<std::uint32_t>(bytes.size());
  r.payloadCrc = fv::crc32c(bytes.data(), bytes.size());
  for (int l = 0; l < fv::kMaxLeafLods; ++l) {
    r.lodIndexCount[l] = leaf.lodIndexCount[l];
    r.lodError[l] = leaf.lodError[l];
  }
  fv::LeafView v;
  ASSERT_EQ(fv::validateLeafPayload(r, bytes.data(), bytes.size(), &v), "");
  ASSERT_EQ(v.lodCount, leaf.lodCount);
  std::uint32_t at = r.indexCount;
  for (std::uint32_t l = 0; l < v.lodCount; ++l) {
    EXPECT_EQ(v.lodFirstIndex[l], at);
    EXPECT_EQ(v.lodIndexCount[l], leaf.lodIndexCount[l]);
    EXPECT_EQ(v.lodError[l], leaf.lodError[l]);
    const auto* idx = static_cast<const std::uint16_t*>(v.indices);
    EXPECT_EQ(idx[at], leaf.lodIndices[at - r.indexCount]);
    at += v.lodIndexCount[l];
  }
  fv::NodeRecord bad = r;
  bad.lodIndexCount[0] += 3;
  EXPECT_NE(fv::validateLeafPayload(bad, bytes.data(), bytes.size(), nullptr), "");
  bad = r;
  bad.lodIndexCount[1] = 0;
  EXPECT_NE(fv::validateLeafPayload(bad, bytes.data(), bytes.size(), nullptr), "") << "a gap between levels";
  bad = r;
  bad.lodError[2] = -1.0f;
  EXPECT_NE(fv::validateLeafPayload(bad, bytes.data(), bytes.size(), nullptr), "");
  // A level naming a vertex the leaf does not have.
  std::vector<std::uint8_t> corrupt = bytes;
  const std::uint16_t far = 0xFFFF;
  std::memcpy(corrupt.data() + v.indicesOffset + std::size_t(v.lodFirstIndex[0]) * 2, &far, 2);
  bad = r;
  bad.payloadCrc = fv::crc32c(corrupt.data(), corrupt.size());
  EXPECT_NE(fv::validateLeafPayload(bad, corrupt.data(), corrupt.size(), nullptr), "");
}
