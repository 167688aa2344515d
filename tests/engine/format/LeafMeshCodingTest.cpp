#include <fv/format/LeafGrid.h>
#include <fv/format/LeafMeshCoding.h>
#include <fv/format/PayloadCodec.h>

#include <gtest/gtest.h>

#include <cstring>
#include <random>

namespace {

// A leaf as fv-build makes them, a list: a wavy grid of n x n vertices, two triangles
// a quad, and a coarser level over every other vertex, both turned as the builder
// turns them unless `turned` is false.
fv::LeafData gridLeaf(std::uint32_t n, bool turned = true) {
  fv::LeafData l;
  for (std::uint32_t y = 0; y < n; ++y)
    for (std::uint32_t x = 0; x < n; ++x) {
      const std::uint64_t gx = 1000000 + x * 37, gy = 2000 + y * 41, gz = 50000 + (x * y) % 97;
      l.positions.push_back(gx | (gy << 21) | (gz << 42));
      l.normals.push_back(0x7F000000u | (x << 8) | y);
      l.colors.push_back(0xFF000000u | ((100 + x % 64) << 16) | ((120 + y % 64) << 8) | 90);
    }
  const auto quads = [&](std::vector<std::uint32_t>& out, std::uint32_t step) {
    for (std::uint32_t y = 0; y + step < n; y += step)
      for (std::uint32_t x = 0; x + step < n; x += step) {
        const std::uint32_t a = y * n + x, b = a + step, c = a + step * n, d = c + step;
        out.insert(out.end(), {a, b, d, a, d, c});
      }
  };
  quads(l.indices, 1);
  l.triangles = static_cast<std::uint32_t>(l.indices.size() / 3);
  quads(l.lodIndices, 2);
  l.lodIndexCount[0] = static_cast<std::uint32_t>(l.lodIndices.size());
  l.lodError[0] = 3.0f;
  l.lodCount = 1;
  if (turned) {
    fv::rotateTrianglesAsCoded(l.indices);
    fv::rotateTrianglesAsCoded(l.lodIndices);
  }
  return l;
}

struct Encoded {
  fv::LeafData leaf;
  fv::NodeRecord record{};
  std::vector<std::uint8_t> raw;
  explicit Encoded(fv::LeafData l) : leaf(std::move(l)) {
    std::uint16_t flags = 0;
    raw = fv::encodeLeaf(leaf, &flags);
    fv::setLeafCounts(record, leaf, flags);
  }
  std::string decode(const std::vector<std::uint8_t>& coded, std::vector<std::uint8_t>* out = nullptr) const {
    std::vector<std::uint8_t> back(raw.size(), 0);
    std::string why = fv::decodeLeafMesh(record, coded.data(), coded.size(), back.data());
    if (out) *out = back;
    return why;
  }
};

}  // namespace

// The leaf comes back byte for byte, its own list and its level's, 16- and 32-bit,
// and the coding is well under half the raw payload.
TEST(LeafMeshCoding, ATurnedLeafCodesAndComesBackByteForByte) {
  for (const std::uint32_t n : {40u, 260u}) {  // 1,600 vertices; 67,600: 32-bit indices
    const Encoded e(gridLeaf(n));
    ASSERT_EQ((e.record.flags & fv::kNodeIndex32) != 0, n == 260u);
    const std::vector<std::uint8_t> coded = fv::codeLeafMesh(e.record, e.raw);
    ASSERT_FALSE(coded.empty()) << n;
    EXPECT_LT(coded.size(), e.raw.size() / 2) << n;
    std::vector<std::uint8_t> back;
    ASSERT_EQ(e.decode(coded, &back), "");
    EXPECT_EQ(back, e.raw);
    fv::NodeRecord unpacked = e.record;
    unpacked.flags |= fv::kNodeZstd | fv::kNodeMeshCoded;  // as read: no CRC over the raw bytes
    EXPECT_EQ(fv::validateLeafPayload(unpacked, back.data(), back.size(), nullptr), "");
  }
  // Turning keeps every triangle's vertices and winding, and the triangles' order.
  const fv::LeafData plain = gridLeaf(40, false), turned = gridLeaf(40);
  ASSERT_EQ(plain.indices.size(), turned.indices.size());
  int rotatedTriangles = 0;
  for (std::size_t t = 0; t < plain.indices.size(); t += 3) {
    const std::uint32_t* a = &plain.indices[t];
    const std::uint32_t* b = &turned.indices[t];
    const bool same = (b[0] == a[0] && b[1] == a[1] && b[2] == a[2]) || (b[0] == a[1] && b[1] == a[2] && b[2] == a[0]) ||
                      (b[0] == a[2] && b[1] == a[0] && b[2] == a[1]);
    ASSERT_TRUE(same) << "triangle " << t / 3;
    rotatedTriangles += b[0] != a[0];
  }
  EXPECT_GT(rotatedTriangles, 0);
  // Turned twice is turned once.
  fv::LeafData again = turned;
  fv::rotateTrianglesAsCoded(again.indices);
  EXPECT_EQ(again.indices, turned.indices);
}

// An older builder's leaf, its payload turned in place, is the leaf as built now.
TEST(LeafMeshCoding, ALeafPayloadTurnedInPlaceIsTheLeafBuiltTurned) {
  Encoded old(gridLeaf(40, false));
  const Encoded now(gridLeaf(40));
  ASSERT_NE(old.raw, now.raw);
  fv::rotateLeafPayloadAsCoded(old.record, old.raw);
  EXPECT_EQ(old.raw, now.raw);
  EXPECT_FALSE(fv::codeLeafMesh(old.record, old.raw).empty());
  // A payload that does not match its record is left alone.
  fv::NodeRecord other = old.record;
  ++other.vertexCount;
  std::vector<std::uint8_t> untouched = Encoded(gridLeaf(40, false)).raw;
  fv::rotateLeafPayloadAsCoded(other, untouched);
  EXPECT_EQ(untouched, Encoded(gridLeaf(40, false)).raw);
}

// A list the builder did not turn would come back turned: it is not coded (and so is
// stored another way), rather than read back different.
TEST(LeafMeshCoding, ALeafThatWouldNotComeBackTheSameIsNotCoded) {
  const Encoded unturned(gridLeaf(40, false));
  EXPECT_TRUE(fv::codeLeafMesh(unturned.record, unturned.raw).empty());
  // Nor one that disagrees with its record, nor one without vertices.
  const Encoded e(gridLeaf(40));
  fv::NodeRecord other = e.record;
  ++other.indexCount;
  EXPECT_TRUE(fv::codeLeafMesh(other, e.raw).empty());
  fv::NodeRecord inner = e.record;
  inner.flags = 0;
  EXPECT_TRUE(fv::codeLeafMesh(inner, e.raw).empty());
  const Encoded empty{fv::LeafData{}};
  EXPECT_TRUE(fv::codeLeafMesh(empty.record, empty.raw).empty());
}

// Forged codings get a one-line error or decode to something validateLeafPayload then
// judges, never a read or write out of bounds (run under ASan in CI's sanitizer job).
TEST(LeafMeshCoding, AForgedCodingIsAnErrorNotACrash) {
  const Encoded e(gridLeaf(40));
  const std::vector<std::uint8_t> coded = fv::codeLeafMesh(e.record, e.raw);
  ASSERT_FALSE(coded.empty());
  std::uint32_t sizes[5];
  std::memcpy(sizes, coded.data() + 28, sizeof sizes);

  EXPECT_EQ(e.decode(std::vector<std::uint8_t>(coded.begin(), coded.begin() + 40)), "coded leaf shorter than its header");
  EXPECT_EQ(e.decode(std::vector<std::uint8_t>(coded.begin(), coded.end() - 1)), "coded leaf's streams do not add up to its size");
  // Sizes that add up but cut the streams elsewhere.
  std::vector<std::uint8_t> moved = coded;
  const std::uint32_t shifted[5] = {sizes[0] - 5, sizes[1] + 5, sizes[2], sizes[3], sizes[4]};
  std::memcpy(moved.data() + 28, shifted, sizeof shifted);
  EXPECT_NE(e.decode(moved).find("do not decode"), std::string::npos) << e.decode(moved);
  // A corner so far out that a vertex lands off the grid.
  std::vector<std::uint8_t> far = coded;
  const std::uint32_t corner = fv::kLeafGridMax;
  std::memcpy(far.data() + 16, &corner, 4);
  EXPECT_NE(e.decode(far).find("off the leaf grid"), std::string::npos) << e.decode(far);
  // Levels the record does not have.
  fv::NodeRecord noLevels = e.record;
  noLevels.lodIndexCount[0] = 0;
  noLevels.lodError[0] = 0.0f;
  std::vector<std::uint8_t> back(fv::rawPayloadBytes(noLevels), 0);
  EXPECT_EQ(fv::decodeLeafMesh(noLevels, coded.data(), coded.size(), back.data()), "coded leaf's levels disagree with the record");

  // Any byte flipped: an error, or a payload to validate.
  std::mt19937 rng(11);
  int errors = 0, decoded = 0, valid = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<std::uint8_t> bad = coded;
    for (int k = 0, flips = 1 + trial % 3; k < flips; ++k) bad[rng() % bad.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
    std::vector<std::uint8_t> out;
    if (!e.decode(bad, &out).empty()) {
      ++errors;
      continue;
    }
    ++decoded;
    fv::NodeRecord r = e.record;
    r.flags |= fv::kNodeZstd | fv::kNodeMeshCoded;  // unpacked: no CRC over these bytes
    valid += fv::validateLeafPayload(r, out.data(), out.size(), nullptr).empty();
  }
  EXPECT_GT(errors, 0);
  EXPECT_GT(decoded, 0);  // attribute bytes decode to other attributes
  EXPECT_GT(valid, 0);
}
