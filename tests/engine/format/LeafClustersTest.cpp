#include <fv/format/LeafClusters.h>

#include <fv/format/Checksum.h>
#include <fv/format/LeafGrid.h>
#include <fv/format/PayloadCodec.h>
#include <fv/format/TreeIndex.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>

namespace {

using Tri = std::array<std::uint32_t, 3>;

// A leaf of `vertices` random grid points and the given indices, encoded and
// validated as the runtime does.
struct EncodedLeaf {
  fv::LeafData data;
  std::vector<std::uint8_t> payload;
  fv::LeafView view;
};

EncodedLeaf encoded(std::uint32_t vertices, std::vector<std::uint32_t> indices, bool strip, std::uint32_t triangles) {
  EncodedLeaf e;
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::uint32_t> g(0, fv::kLeafGridMax);
  for (std::uint32_t i = 0; i < vertices; ++i) {
    e.data.positions.push_back(std::uint64_t(g(rng)) | (std::uint64_t(g(rng)) << 21) | (std::uint64_t(g(rng)) << 42));
    e.data.normals.push_back(0);
    e.data.colors.push_back(0xFFFFFFFFu);
  }
  e.data.indices = std::move(indices);
  e.data.strip = strip;
  e.data.triangles = triangles;
  std::uint16_t flags = 0;
  e.payload = fv::encodeLeaf(e.data, &flags);
  fv::NodeRecord r{};
  r.flags = flags;
  r.payloadBytes = static_cast<std::uint32_t>(e.payload.size());
  r.payloadCrc = fv::crc32c(e.payload.data(), e.payload.size());
  r.vertexCount = vertices;
  r.indexCount = static_cast<std::uint32_t>(e.data.indices.size());
  r.count[3] = triangles;
  EXPECT_EQ(fv::validateLeafPayload(r, e.payload.data(), e.payload.size(), &e.view), "");
  return e;
}

// The triangles a strip (or list) range draws, each with its winding as GL draws it.
std::vector<Tri> trianglesOf(const std::vector<std::uint32_t>& idx, std::size_t first, std::size_t count, bool strip) {
  std::vector<Tri> out;
  if (!strip) {
    for (std::size_t t = first; t + 2 < first + count; t += 3) out.push_back({idx[t], idx[t + 1], idx[t + 2]});
    return out;
  }
  std::size_t run = 0;
  for (std::size_t i = first; i < first + count; ++i) {
    if (idx[i] == fv::kStripRestart32) {
      run = 0;
      continue;
    }
    if (++run < 3) continue;
    const bool odd = (run - 3) % 2 == 1;  // odd triangles of a strip are drawn reversed
    out.push_back(odd ? Tri{idx[i - 1], idx[i - 2], idx[i]} : Tri{idx[i - 2], idx[i - 1], idx[i]});
  }
  return out;
}

// Every triangle exactly once and with the same winding, boxes holding their vertices.
void expectClustersCover(const EncodedLeaf& e, const std::vector<fv::LeafCluster>& clusters, std::uint32_t target) {
  const auto& idx = e.data.indices;
  std::vector<Tri> whole = trianglesOf(idx, 0, idx.size(), e.data.strip), parts;
  std::uint32_t next = 0;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    const fv::LeafCluster& k = clusters[c];
    EXPECT_LE(k.firstIndex, next) << "clusters follow the stream (a strip cut shares two indices at most)";
    EXPECT_GE(k.firstIndex + 2, next);
    next = k.firstIndex + k.indexCount;
    const std::vector<Tri> t = trianglesOf(idx, k.firstIndex, k.indexCount, e.data.strip);
    EXPECT_EQ(t.size(), k.triangles);
    if (c + 1 < clusters.size()) {
      EXPECT_GE(k.triangles, target);
      EXPECT_LE(k.triangles, 2 * target);
    }
    for (const Tri& tri : t)
      for (std::uint32_t v : tri) {
        const glm::uvec3 g = fv::unpackLeafGrid(e.data.positions[v]);
        for (int a = 0; a < 3; ++a) {
          EXPECT_LE(k.lo[a], g[a]);
          EXPECT_GE(k.hi[a], g[a]);
        }
      }
    parts.insert(parts.end(), t.begin(), t.end());
  }
  EXPECT_EQ(parts, whole);
}

}  // namespace

TEST(LeafClusters, ListClustersHoldEveryTriangleOnceInOrder) {
  std::mt19937 rng(1);
  std::uniform_int_distribution<std::uint32_t> v(0, 299);
  std::vector<std::uint32_t> idx;
  for (int t = 0; t < 1000; ++t)
    for (int k = 0; k < 3; ++k) idx.push_back(v(rng));
  const EncodedLeaf e = encoded(300, idx, false, 1000);
  const auto clusters = fv::leafClusters(e.view, 128);
  ASSERT_EQ(clusters.size(), 8u);  // 7 x 128 + 104
  EXPECT_EQ(clusters.back().triangles, 104u);
  expectClustersCover(e, clusters, 128);
}

TEST(LeafClusters, StripClustersEndAtRestartsOrCutALongStripAtAnEvenTriangle) {
  std::mt19937 rng(2);
  for (const std::uint32_t vertices : {300u, 70001u}) {
    std::uniform_int_distribution<std::uint32_t> vv(0, vertices - 1);
    std::vector<std::uint32_t> idx;
    std::uint32_t triangles = 0;
    // Short strips, then one strip of 1000 triangles, then short ones again.
    for (int s = 0; s < 60; ++s) {
      const int len = 3 + s % 9;
      if (!idx.empty()) idx.push_back(fv::kStripRestart32);
      for (int i = 0; i < len; ++i) idx.push_back(vv(rng));
      triangles += len - 2;
      if (s == 30) {
        idx.push_back(fv::kStripRestart32);
        for (int i = 0; i < 1002; ++i) idx.push_back(vv(rng));
        triangles += 1000;
      }
    }
    const EncodedLeaf e = encoded(vertices, idx, true, triangles);
    EXPECT_EQ(e.view.index32, vertices > 65535);
    const auto clusters = fv::leafClusters(e.view, 64);
    std::size_t cutInside = 0;  // clusters starting inside a strip
    for (const fv::LeafCluster& k : clusters)
      cutInside += k.firstIndex > 0 && idx[k.firstIndex - 1] != fv::kStripRestart32;
    EXPECT_GE(cutInside, 1000u / 128);
    expectClustersCover(e, clusters, 64);
  }
}

TEST(LeafClusters, ALeafWithoutTrianglesHasNone) {
  fv::LeafView empty;
  EXPECT_TRUE(fv::leafClusters(empty).empty());
}
