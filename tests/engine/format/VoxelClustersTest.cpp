#include <fv/format/VoxelClusters.h>

#include <fv/format/Checksum.h>
#include <fv/format/PayloadCodec.h>
#include <fv/format/TreeIndex.h>

#include <gtest/gtest.h>

#include <random>

namespace {

// An inner payload of random voxels per class, validated as the runtime does.
struct EncodedInner {
  fv::InnerData data;
  std::vector<std::uint8_t> payload;
  fv::InnerView view;
};

EncodedInner encoded(std::uint32_t k1a, std::uint32_t k1b, std::uint32_t k2) {
  EncodedInner e;
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> q(0, 65535);
  const auto pos = [&](std::uint16_t* p) {
    for (int a = 0; a < 3; ++a) p[a] = static_cast<std::uint16_t>(q(rng));
  };
  for (std::uint32_t i = 0; i < k1a + k1b; ++i) {
    fv::K1Voxel v{};
    pos(v.pos);
    (i < k1a ? e.data.k1a : e.data.k1b).push_back(v);
  }
  for (std::uint32_t i = 0; i < k2; ++i) {
    fv::K2Voxel v{};
    pos(v.pos);
    e.data.k2.push_back(v);
  }
  e.payload = fv::encodeInner(e.data);
  fv::NodeRecord r{};
  r.payloadBytes = static_cast<std::uint32_t>(e.payload.size());
  r.payloadCrc = fv::crc32c(e.payload.data(), e.payload.size());
  r.count[0] = k1a;
  r.count[1] = k1b;
  r.count[2] = k2;
  r.voxelSize = 1.0f;
  EXPECT_EQ(fv::validateInnerPayload(r, e.payload.data(), e.payload.size(), &e.view), "");
  return e;
}

const std::uint16_t* positionOf(const fv::InnerData& d, std::uint32_t cls, std::uint32_t i) {
  return cls == 0 ? d.k1a[i].pos : cls == 1 ? d.k1b[i].pos : d.k2[i].pos;
}

}  // namespace

TEST(VoxelClusters, EveryVoxelOnceInStreamOrderInsideItsClustersBox) {
  const std::uint32_t counts[3] = {1000, 0, 513};
  const EncodedInner e = encoded(counts[0], counts[1], counts[2]);
  const auto clusters = fv::voxelClusters(e.payload.data(), e.view, 256);
  // 1000 = 3 × 256 + 232; 513 = 2 × 256 + 1; the empty class has none.
  ASSERT_EQ(clusters.size(), 4u + 3u);
  std::uint32_t next[3] = {0, 0, 0};
  for (const fv::VoxelCluster& k : clusters) {
    ASSERT_LT(k.cls, 3u);
    EXPECT_EQ(k.first, next[k.cls]) << "consecutive runs, in stream order";
    EXPECT_TRUE(k.count == 256 || k.first + k.count == counts[k.cls]) << "only a class's last cluster is short";
    next[k.cls] = k.first + k.count;
    for (std::uint32_t i = k.first; i < k.first + k.count; ++i) {
      const std::uint16_t* p = positionOf(e.data, k.cls, i);
      for (int a = 0; a < 3; ++a) {
        EXPECT_LE(k.lo[a], p[a]);
        EXPECT_GE(k.hi[a], p[a]);
      }
    }
    // The box is the tightest: each bound is some voxel's coordinate.
    for (int a = 0; a < 3; ++a) {
      bool lo = false, hi = false;
      for (std::uint32_t i = k.first; i < k.first + k.count; ++i) {
        lo |= positionOf(e.data, k.cls, i)[a] == k.lo[a];
        hi |= positionOf(e.data, k.cls, i)[a] == k.hi[a];
      }
      EXPECT_TRUE(lo && hi);
    }
  }
  for (int c = 0; c < 3; ++c) EXPECT_EQ(next[c], counts[c]);
}

TEST(VoxelClusters, AnEmptyNodeHasNone) {
  const EncodedInner e = encoded(0, 0, 0);
  EXPECT_TRUE(fv::voxelClusters(e.payload.data(), e.view).empty());
}
