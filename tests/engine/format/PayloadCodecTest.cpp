#include <fv/format/Checksum.h>
#include <fv/format/PayloadCodec.h>
#include <fv/format/TreeIndex.h>

#include <gtest/gtest.h>

#include <cstring>

namespace {

fv::NodeRecord recordFor(const std::vector<std::uint8_t>& payload, std::uint16_t flags, const fv::LeafData* leaf,
                         const fv::InnerData* inner) {
  fv::NodeRecord r{};
  r.flags = flags;
  r.payloadBytes = static_cast<std::uint32_t>(payload.size());
  r.payloadCrc = fv::crc32c(payload.data(), payload.size());
  if (leaf) {
    r.vertexCount = static_cast<std::uint32_t>(leaf->positions.size());
    r.indexCount = static_cast<std::uint32_t>(leaf->indices.size());
    r.count[3] = leaf->triangles;
  }
  if (inner) {
    r.count[0] = static_cast<std::uint32_t>(inner->k1a.size());
    r.count[1] = static_cast<std::uint32_t>(inner->k1b.size());
    r.count[2] = static_cast<std::uint32_t>(inner->k2.size());
    r.voxelSize = 1.0f;
  }
  return r;
}

fv::LeafData smallLeaf(bool strip) {
  fv::LeafData l;
  for (std::uint32_t i = 0; i < 6; ++i) {
    l.positions.push_back(i * 1000003ull);
    l.normals.push_back(i);
    l.colors.push_back(0xFF000000u | i);
  }
  if (strip) {
    l.indices = {0, 1, 2, 3, fv::kStripRestart32, 3, 4, 5};
    l.strip = true;
    l.triangles = 3;
  } else {
    l.indices = {0, 1, 2, 2, 1, 3, 3, 4, 5};
    l.triangles = 3;
  }
  return l;
}

}  // namespace

TEST(PayloadCodec, LeafRoundTripsAndEveryCorruptionIsCaught) {
  for (bool strip : {false, true}) {
    const fv::LeafData l = smallLeaf(strip);
    std::uint16_t flags = 0;
    const auto p = fv::encodeLeaf(l, &flags);
    EXPECT_EQ(p.size() % 8, 0u);
    const fv::NodeRecord r = recordFor(p, flags, &l, nullptr);
    fv::LeafView v;
    ASSERT_EQ(fv::validateLeafPayload(r, p.data(), p.size(), &v), "");
    EXPECT_EQ(v.vertexCount, 6u);
    EXPECT_EQ(v.strip, strip);
    std::uint64_t pos;
    std::memcpy(&pos, p.data() + v.positionsOffset + 5 * 8, 8);
    EXPECT_EQ(pos, 5 * 1000003ull);
    // Any flipped byte fails the CRC; a record that lies about sizes fails too.
    for (std::size_t i = 0; i < p.size(); ++i) {
      auto bad = p;
      bad[i] ^= 0x40;
      EXPECT_NE(fv::validateLeafPayload(r, bad.data(), bad.size(), nullptr), "") << i;
    }
    for (std::size_t n = 0; n < p.size(); ++n) EXPECT_NE(fv::validateLeafPayload(r, p.data(), n, nullptr), "");
    fv::NodeRecord lie = r;
    lie.vertexCount = 5;
    EXPECT_NE(fv::validateLeafPayload(lie, p.data(), p.size(), nullptr), "");
  }
}

TEST(PayloadCodec, IndexOutOfRangeIsRejectedEvenWithAGoodChecksum) {
  fv::LeafData l = smallLeaf(false);
  l.indices[4] = 6;  // names a vertex that does not exist
  std::uint16_t flags = 0;
  const auto p = fv::encodeLeaf(l, &flags);
  const fv::NodeRecord r = recordFor(p, flags, &l, nullptr);
  EXPECT_NE(fv::validateLeafPayload(r, p.data(), p.size(), nullptr).find("names vertex 6"), std::string::npos);
}

TEST(PayloadCodec, InnerRoundTrip) {
  fv::InnerData in;
  for (int i = 0; i < 5; ++i) {
    in.k1a.push_back({{std::uint16_t(i), 2, 3}, 7u, 8u, 9u});
    if (i < 3) in.k2.push_back({{1, 1, std::uint16_t(i)}, {1, 2, 3, 4, 5, 6}, {6, 5, 4, 3, 2, 1}});
  }
  const auto p = fv::encodeInner(in);
  const fv::NodeRecord r = recordFor(p, 0, nullptr, &in);
  fv::InnerView v;
  ASSERT_EQ(fv::validateInnerPayload(r, p.data(), p.size(), &v), "");
  EXPECT_EQ(v.cls[0].count, 5u);
  EXPECT_EQ(v.cls[1].count, 0u);
  EXPECT_EQ(v.cls[2].count, 3u);
  std::uint32_t c;
  std::memcpy(&c, p.data() + v.cls[2].frontOffset + (2 * 6 + 1) * 4, 4);
  EXPECT_EQ(c, 5u);
  std::uint16_t q[3];
  std::memcpy(q, p.data() + v.cls[0].positionsOffset + 4 * 6, 6);
  EXPECT_EQ(q[0], 4);
}

TEST(TreeIndex, SerializedIndexParsesAndCorruptionNamesTheNode) {
  fv::TreeIndex t;
  t.header.quantStep = 0.01;
  t.header.levelCount = 2;
  const fv::LeafData l = smallLeaf(false);
  std::uint16_t flags = 0;
  const auto leaf = fv::encodeLeaf(l, &flags);
  fv::InnerData inner;
  inner.k1a.push_back({{0, 0, 0}, 1, 2, 3});
  const auto in = fv::encodeInner(inner);
  fv::NodeRecord root = recordFor(in, 0, nullptr, &inner);
  root.parent = fv::kNoNode;
  root.child[0] = 1;
  root.child[1] = 2;
  for (int a = 0; a < 3; ++a) root.boundsMax[a] = 10;
  root.payloadOffset = sizeof(fv::DataHeader);
  fv::NodeRecord a = recordFor(leaf, flags, &l, nullptr), b = a;
  a.parent = b.parent = 0;
  a.level = b.level = 1;
  a.child[0] = a.child[1] = b.child[0] = b.child[1] = fv::kNoNode;
  for (int k = 0; k < 3; ++k) a.boundsMax[k] = b.boundsMax[k] = 5;
  a.payloadOffset = root.payloadOffset + root.payloadBytes;
  b.payloadOffset = a.payloadOffset + a.payloadBytes;
  t.nodes = {root, a, b};
  t.header.dataBytes = b.payloadOffset + b.payloadBytes;
  const auto bytes = fv::serializeIndex(t);
  EXPECT_NO_THROW(fv::parseIndex(bytes.data(), bytes.size(), "x.idx"));
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    auto bad = bytes;
    bad[i] ^= 0x01;
    EXPECT_THROW(fv::parseIndex(bad.data(), bad.size(), "x.idx"), std::exception) << i;
  }
  // A structural lie with correct checksums: child box outside the parent.
  fv::TreeIndex u = t;
  u.nodes[2].boundsMax[0] = 20;
  const auto ub = fv::serializeIndex(u);
  try {
    fv::parseIndex(ub.data(), ub.size(), "x.idx");
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("node 2"), std::string::npos) << e.what();
  }
}
