#include <fv/format/Checksum.h>
#include <fv/format/LeafMeshCoding.h>
#include <fv/format/PayloadCodec.h>
#include <fv/format/PayloadCompression.h>
#include <fv/format/TreeIndex.h>

#include <gtest/gtest.h>

#include <cstddef>
#include <cstring>
#include <random>

#include <zstd.h>

namespace {

// A leaf as fv-build makes them: grid positions along a surface, normals and colours
// that vary slowly, a strip.
fv::LeafData surfaceLeaf() {
  fv::LeafData l;
  for (std::uint32_t y = 0; y < 20; ++y)
    for (std::uint32_t x = 0; x < 20; ++x) {
      l.positions.push_back((std::uint64_t{x * 37} << 42) | (std::uint64_t{y * 41} << 21) | (x * y));
      l.normals.push_back(0x7F000000u | (x << 8) | y);
      l.colors.push_back(0xFF000000u | ((100 + x) << 16) | ((120 + y) << 8) | 90);
    }
  for (std::uint32_t y = 0; y + 1 < 20; ++y) {
    for (std::uint32_t x = 0; x < 20; ++x) {
      l.indices.push_back(y * 20 + x);
      l.indices.push_back((y + 1) * 20 + x);
    }
    l.indices.push_back(fv::kStripRestart32);
    l.triangles += 38;
  }
  l.indices.pop_back();
  l.strip = true;
  return l;
}

// A grid of n x n vertices, two triangles a quad as a list, not turned as the
// builder turns them (so it does not code: an older builder's leaf); `flat`: all in
// one plane with one normal and one colour (so it codes far too small).
fv::LeafData gridListLeaf(std::uint32_t n, bool flat) {
  fv::LeafData l;
  for (std::uint32_t y = 0; y < n; ++y)
    for (std::uint32_t x = 0; x < n; ++x) {
      l.positions.push_back((std::uint64_t{flat ? 0 : x * y % 31} << 42) | (std::uint64_t{y * 10} << 21) | (x * 10));
      l.normals.push_back(flat ? 0x7F000000u : 0x7F000000u | (x << 8) | y);
      l.colors.push_back(flat ? 0xFF808080u : 0xFF000000u | ((100 + x % 64) << 16) | ((120 + y % 64) << 8) | 90);
    }
  for (std::uint32_t y = 0; y + 1 < n; ++y)
    for (std::uint32_t x = 0; x + 1 < n; ++x) {
      const std::uint32_t a = y * n + x, b = a + 1, c = a + n, d = c + 1;
      l.indices.insert(l.indices.end(), {a, b, d, a, d, c});
    }
  l.triangles = static_cast<std::uint32_t>(l.indices.size() / 3);
  return l;
}

fv::NodeRecord leafRecord(const fv::LeafData& l, std::uint16_t flags, const std::vector<std::uint8_t>& stored) {
  fv::NodeRecord r{};
  fv::setLeafCounts(r, l, flags);
  r.payloadBytes = static_cast<std::uint32_t>(stored.size());
  r.payloadCrc = fv::crc32c(stored.data(), stored.size());
  return r;
}

// `bytes` as one zstd frame padded to 8: kNodeZstd's frame of a raw payload, or a
// forged one around any content.
std::vector<std::uint8_t> frameOf(const std::vector<std::uint8_t>& bytes) {
  std::vector<std::uint8_t> z(ZSTD_compressBound(bytes.size()));
  z.resize(ZSTD_compress(z.data(), z.size(), bytes.data(), bytes.size(), 3));
  z.resize((z.size() + 7) / 8 * 8, 0);
  return z;
}

// surfaceLeaf() encoded and compressed at level 9: its raw payload, the stored frame,
// and the record flags of both (the leaf's own, and how it was compressed).
struct CompressedLeaf {
  fv::LeafData leaf = surfaceLeaf();
  std::uint16_t flags = 0, how = 0;
  std::vector<std::uint8_t> raw, z;
  CompressedLeaf() {
    raw = fv::encodeLeaf(leaf, &flags);
    flags |= fv::kNodeLeaf;
    z = fv::compressPayload(leafRecord(leaf, flags, {}), raw, 9, &how);
  }
};

}  // namespace

TEST(PayloadCompression, ACompressedPayloadUnpacksToTheRawOne) {
  const CompressedLeaf c;
  const fv::LeafData& l = c.leaf;
  const std::uint16_t flags = c.flags;
  std::uint16_t how = c.how;
  const std::vector<std::uint8_t>&raw = c.raw, &z = c.z;
  ASSERT_FALSE(z.empty());
  EXPECT_EQ(how, fv::kNodeZstd | fv::kNodeMeshCoded);  // a strip coded by the sequence codec
  EXPECT_EQ(z.size() % 8, 0u);
  EXPECT_LT(z.size(), raw.size() / 2);
  const fv::NodeRecord r = leafRecord(l, flags | how, z);
  EXPECT_EQ(fv::rawPayloadBytes(r), raw.size());
  std::vector<std::uint8_t> bytes = z;
  ASSERT_EQ(fv::unpackPayload(r, bytes), "");
  EXPECT_EQ(bytes, raw);
  fv::LeafView v;
  EXPECT_EQ(fv::validateLeafPayload(r, bytes.data(), bytes.size(), &v), "");
  EXPECT_EQ(v.vertexCount, 400u);
  // A raw record's bytes are left as they are.
  const fv::NodeRecord plain = leafRecord(l, flags, raw);
  bytes = raw;
  EXPECT_EQ(fv::unpackPayload(plain, bytes), "");
  EXPECT_EQ(bytes, raw);
  // Inner payloads too.
  fv::InnerData inner;
  for (std::uint16_t i = 0; i < 300; ++i) inner.k1a.push_back({{i, std::uint16_t(2 * i), 7}, 0x40004000u, 0xFF808080u, 0xFF707070u});
  const std::vector<std::uint8_t> rawInner = fv::encodeInner(inner), zi = fv::compressPayload(fv::NodeRecord{}, rawInner, 3, &how);
  ASSERT_FALSE(zi.empty());
  EXPECT_EQ(how, fv::kNodeZstd);
  fv::NodeRecord ri{};
  ri.flags = fv::kNodeZstd;
  ri.count[0] = 300;
  ri.payloadBytes = static_cast<std::uint32_t>(zi.size());
  ri.payloadCrc = fv::crc32c(zi.data(), zi.size());
  bytes = zi;
  ASSERT_EQ(fv::unpackPayload(ri, bytes), "");
  EXPECT_EQ(bytes, rawInner);
  EXPECT_EQ(fv::validateInnerPayload(ri, bytes.data(), bytes.size(), nullptr), "");
  // What would not shrink is stored raw.
  std::mt19937 rng(3);
  std::vector<std::uint8_t> noise(64);
  for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
  EXPECT_TRUE(fv::compressPayload(fv::NodeRecord{}, noise, 19, &how).empty());
  EXPECT_EQ(how, 0);
  // A leaf that does not code is compressed as byte planes.
  const fv::LeafData unturned = gridListLeaf(30, false);
  std::uint16_t listFlags = 0;
  const std::vector<std::uint8_t> rawList = fv::encodeLeaf(unturned, &listFlags);
  const std::vector<std::uint8_t> zl = fv::compressPayload(leafRecord(unturned, listFlags, {}), rawList, 9, &how);
  ASSERT_EQ(how, fv::kNodeZstd | fv::kNodePlanes);
  bytes = zl;
  const fv::NodeRecord rl = leafRecord(unturned, listFlags | how, zl);
  ASSERT_EQ(fv::unpackPayload(rl, bytes), "");
  EXPECT_EQ(bytes, rawList);
  EXPECT_EQ(fv::validateLeafPayload(rl, bytes.data(), bytes.size(), nullptr), "");
  // A leaf that codes past the readers' bound (a flat, regular grid: 2,500 times) is
  // compressed the other ways, within it, rather than stored raw.
  fv::LeafData flat = gridListLeaf(128, true);
  fv::rotateTrianglesAsCoded(flat.indices);
  std::uint16_t flatFlags = 0;
  const std::vector<std::uint8_t> rawFlat = fv::encodeLeaf(flat, &flatFlags);
  const fv::NodeRecord flatRecord = leafRecord(flat, flatFlags, {});
  const std::vector<std::uint8_t> coded = fv::codeLeafMesh(flatRecord, rawFlat);
  ASSERT_FALSE(coded.empty());
  const std::vector<std::uint8_t> zf = fv::compressPayload(flatRecord, rawFlat, 9, &how);
  ASSERT_FALSE(zf.empty());
  EXPECT_EQ(how & (fv::kNodeZstd | fv::kNodeMeshCoded), fv::kNodeZstd);
  EXPECT_LE(rawFlat.size(), zf.size() * fv::kMaxCompressionRatio);
  bytes = zf;
  const fv::NodeRecord rf = leafRecord(flat, flatFlags | how, zf);
  ASSERT_EQ(fv::unpackPayload(rf, bytes), "");
  EXPECT_EQ(bytes, rawFlat);
  // 32-bit indices: a leaf of 70000 vertices.
  fv::LeafData wide;
  for (std::uint32_t i = 0; i < 70000; ++i) {  // a noisy cloud: it must not shrink past the readers' bound
    wide.positions.push_back(std::uint64_t{rng()} << 20 | (rng() & 0xFFFFF));
    wide.normals.push_back(rng());
    wide.colors.push_back(0xFF000000u | (rng() & 0xFFFFFF));
  }
  for (std::uint32_t i = 0; i + 2 < 70000; i += 3) wide.indices.insert(wide.indices.end(), {i, i + 1, i + 2});
  wide.triangles = static_cast<std::uint32_t>(wide.indices.size() / 3);
  std::uint16_t wideFlags = 0;
  const std::vector<std::uint8_t> rawWide = fv::encodeLeaf(wide, &wideFlags);
  ASSERT_TRUE(wideFlags & fv::kNodeIndex32);
  const std::vector<std::uint8_t> zw = fv::compressPayload(leafRecord(wide, wideFlags, {}), rawWide, 3, &how);
  ASSERT_EQ(how, fv::kNodeZstd | fv::kNodeMeshCoded);  // disjoint triangles: nothing for the codec to turn
  bytes = zw;
  const fv::NodeRecord rw = leafRecord(wide, wideFlags | fv::kNodeLeaf | how, zw);
  ASSERT_EQ(fv::unpackPayload(rw, bytes), "");
  EXPECT_EQ(bytes, rawWide);
  EXPECT_EQ(fv::validateLeafPayload(rw, bytes.data(), bytes.size(), nullptr), "");
}

// Every way a stored frame can disagree with its record is a one-line error, before
// anything is trusted or allocated by it.
TEST(PayloadCompression, AFrameThatDisagreesWithItsRecordIsRefused) {
  const CompressedLeaf c;
  const fv::LeafData& l = c.leaf;
  const std::uint16_t flags = c.flags | c.how;
  const std::vector<std::uint8_t>& z = c.z;
  const auto unpack = [](const fv::NodeRecord& r, std::vector<std::uint8_t> bytes) { return fv::unpackPayload(r, bytes); };
  // A flipped byte: the stored checksum.
  std::vector<std::uint8_t> flipped = z;
  flipped[z.size() / 2] ^= 0x10;
  EXPECT_EQ(unpack(leafRecord(l, flags, z), flipped), "payload checksum mismatch");
  EXPECT_NE(unpack(leafRecord(l, flags, z), std::vector<std::uint8_t>(z.begin(), z.end() - 8)).find("payload size"), std::string::npos);
  // Counts that say another size than the frame holds: a raw payload's frame must
  // hold exactly the raw size, a coded leaf's at most that, and its streams what the
  // counts say.
  const std::vector<std::uint8_t> plain = frameOf(c.raw);
  fv::NodeRecord more = leafRecord(l, c.flags | fv::kNodeZstd, plain);
  ++more.vertexCount;
  EXPECT_NE(unpack(more, plain).find("the record's counts"), std::string::npos) << unpack(more, plain);
  fv::NodeRecord fewer = leafRecord(l, flags, z);
  ASSERT_TRUE(flags & fv::kNodeMeshCoded);
  --fewer.vertexCount;
  std::vector<std::uint8_t> fewerBytes = z;  // decodes (the codec reads what it is asked for), then fails its check
  ASSERT_EQ(fv::unpackPayload(fewer, fewerBytes), "");
  EXPECT_EQ(fv::validateLeafPayload(fewer, fewerBytes.data(), fewerBytes.size(), nullptr), "leaf counts disagree with the record");
  fv::NodeRecord tiny = leafRecord(l, flags, z);
  tiny.vertexCount = 1;
  tiny.indexCount = 3;
  tiny.count[3] = 1;
  EXPECT_NE(unpack(tiny, z).find("at most"), std::string::npos) << unpack(tiny, z);
  // A frame followed by more than padding, or by padding that is not zero.
  std::vector<std::uint8_t> longer = z;
  longer.resize(z.size() + 8, 0);
  EXPECT_EQ(unpack(leafRecord(l, flags, longer), longer), "bytes after the compressed payload's frame");
  // Bytes that are no zstd frame.
  std::vector<std::uint8_t> notFrame(z.size(), 0x55);
  EXPECT_NE(unpack(leafRecord(l, flags, notFrame), notFrame).find("not a zstd frame"), std::string::npos);
  // A record claiming far more raw bytes than any frame of this size holds.
  fv::NodeRecord huge = leafRecord(l, flags, z);
  huge.vertexCount = 1u << 30;
  EXPECT_NE(unpack(huge, z).find("compressed payload of"), std::string::npos) << unpack(huge, z);
}

// A compressed record parses in a version 3 index and not in an older one, a
// mesh-coded leaf only in a version 4 one, and a stored size must be a multiple of 8
// and smaller than the raw one.
TEST(PayloadCompression, OnlyARecentIndexHoldsCompressedRecords) {
  const CompressedLeaf c;
  const std::vector<std::uint8_t>&raw = c.raw, &z = c.z;
  fv::TreeIndex t;
  t.header.quantStep = 0.01;
  t.header.levelCount = 1;
  fv::NodeRecord leaf = leafRecord(c.leaf, c.flags | c.how, z);
  leaf.parent = fv::kNoNode;
  leaf.child[0] = leaf.child[1] = fv::kNoNode;
  for (int a = 0; a < 3; ++a) leaf.boundsMax[a] = 1;
  leaf.payloadOffset = sizeof(fv::DataHeader);
  t.nodes = {leaf};
  t.header.dataBytes = leaf.payloadOffset + leaf.payloadBytes;
  const auto bytes = fv::serializeIndex(t);
  EXPECT_NO_THROW(fv::parseIndex(bytes.data(), bytes.size(), "x.idx"));
  const auto refusal = [](std::vector<std::uint8_t> index, std::uint32_t version) {
    fv::IndexHeader ih;
    std::memcpy(&ih, index.data(), sizeof ih);
    ih.version = version;
    ih.headerCrc = fv::crc32c(&ih, offsetof(fv::IndexHeader, headerCrc));
    std::memcpy(index.data(), &ih, sizeof ih);
    try {
      fv::parseIndex(index.data(), index.size(), "x.idx");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  ASSERT_TRUE(leaf.flags & fv::kNodeMeshCoded);
  // Written as the oldest version that holds the records.
  EXPECT_EQ(t.header.version, 4u);
  fv::TreeIndex planes = t, plain = t;
  planes.nodes[0].flags = static_cast<std::uint16_t>(c.flags | fv::kNodeZstd | fv::kNodePlanes);
  plain.nodes[0].flags = c.flags;
  EXPECT_EQ(fv::oldestFormatVersionFor(planes), 3u);
  EXPECT_EQ(fv::oldestFormatVersionFor(plain), 2u);
  EXPECT_NE(refusal(bytes, 2).find("a compressed payload in a version 2 index"), std::string::npos) << refusal(bytes, 2);
  EXPECT_NE(refusal(bytes, 3).find("a mesh-coded leaf in a version 3 index"), std::string::npos) << refusal(bytes, 3);
  // Byte planes and mesh coding only in a compressed leaf, and not both.
  for (const auto& [f, mention] : std::vector<std::pair<int, std::string>>{
           {fv::kNodeLeaf | fv::kNodeStrip | fv::kNodePlanes, "byte planes in a payload that is not a compressed leaf's"},
           {fv::kNodeLeaf | fv::kNodeStrip | fv::kNodeMeshCoded, "mesh coding in a payload that is not a compressed leaf's"},
           {fv::kNodeLeaf | fv::kNodeStrip | fv::kNodeZstd | fv::kNodePlanes | fv::kNodeMeshCoded, "or with byte planes"}}) {
    fv::TreeIndex u = t;
    u.nodes[0].flags = static_cast<std::uint16_t>(f);
    const auto ub = fv::serializeIndex(u);
    EXPECT_NE(refusal(ub, fv::kFormatVersion).find(mention), std::string::npos) << refusal(ub, fv::kFormatVersion);
  }
  // A version 3 index with compressed records that are not mesh-coded is read.
  fv::TreeIndex v3 = t;
  v3.nodes[0].flags = static_cast<std::uint16_t>((c.flags | fv::kNodeZstd | fv::kNodePlanes));
  EXPECT_EQ(refusal(fv::serializeIndex(v3), 3), "");
  for (const std::uint32_t stored : {std::uint32_t(z.size() - 4), std::uint32_t(raw.size()), 0u}) {
    fv::TreeIndex u = t;
    u.nodes[0].payloadBytes = stored;
    u.header.dataBytes = leaf.payloadOffset + stored;
    const auto ub = fv::serializeIndex(u);
    EXPECT_THROW(fv::parseIndex(ub.data(), ub.size(), "x.idx"), std::exception) << stored;
  }
}
