#pragma once
// Node payloads: how the builder lays them out and how the runtime checks them.
// Each payload is a few structure-of-arrays streams, each 4-byte aligned, ready to
// become GL vertex buffers as they are.
//
// Leaf:  LeafPayloadHeader | positions u64[v] (LeafGrid.h) | normals u32[v] (octahedral)
//        | colours u32[v] (RGBA8) | indices u16[i] or u32[i] | each coarser level's
//        triangle list, u16 or u32 as the indices (NodeRecord::lodIndexCount) | zero padding to 8
// Inner: InnerPayloadHeader | per class K1a, K1b, K2 with n voxels:
//        positions u16[3n] (in the node box, 0..65535) padded to 4 |
//        K1: normals u32[n], front colours u32[n], back colours u32[n]
//        K2: normals u32[6n], colours u32[6n] (voxel-major: slot k of voxel j at 6j + k)
//        | zero padding to 8

#include <fv/format/ForestFormat.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace fv {

inline constexpr std::uint32_t kLeafMagic = 0x4641454Cu;   // "LEAF"
inline constexpr std::uint32_t kInnerMagic = 0x4C584F56u;  // "VOXL"
inline constexpr std::uint32_t kStripRestart16 = 0xFFFFu;
inline constexpr std::uint32_t kStripRestart32 = 0xFFFFFFFFu;

struct LeafPayloadHeader {
  std::uint32_t magic;        // kLeafMagic
  std::uint32_t vertexCount;  // == NodeRecord::vertexCount
  std::uint32_t indexCount;   // == NodeRecord::indexCount
  std::uint32_t flags;        // NodeFlags (strip, 32-bit indices), == NodeRecord::flags & those
};
static_assert(sizeof(LeafPayloadHeader) == 16);

struct InnerPayloadHeader {
  std::uint32_t magic;     // kInnerMagic
  std::uint32_t count[3];  // voxels per class K1a, K1b, K2 == NodeRecord::count[0..2]
};
static_assert(sizeof(InnerPayloadHeader) == 16);

// Builder-side content.
struct LeafData {
  std::vector<std::uint64_t> positions;
  std::vector<std::uint32_t> normals, colors;
  std::vector<std::uint32_t> indices;  // list triangles, or a strip with restart markers
  bool strip = false;
  std::uint32_t triangles = 0;         // triangles the indices describe
  // Coarser levels, coarsest last: their triangle lists one after the other.
  std::vector<std::uint32_t> lodIndices;
  std::uint32_t lodCount = 0;
  std::uint32_t lodIndexCount[kMaxLeafLods] = {0, 0, 0};
  float lodError[kMaxLeafLods] = {0.0f, 0.0f, 0.0f};  // leaf-grid steps
};

struct K1Voxel {
  std::uint16_t pos[3];
  std::uint32_t normal, front, back;
};
struct K2Voxel {
  std::uint16_t pos[3];
  std::uint32_t normal[6], color[6];
};
struct InnerData {
  std::vector<K1Voxel> k1a, k1b;
  std::vector<K2Voxel> k2;
};

// Serializes; the record's flags say whether indices are 16 or 32 bit (decided here:
// 32-bit only when there are more than 65535 vertices). The record's level fields
// are the caller's to copy from LeafData (setLeafCounts).
std::vector<std::uint8_t> encodeLeaf(const LeafData& leaf, std::uint16_t* flags);
// A leaf record's flags (encodeLeaf's), vertex, index and triangle counts and level
// fields, from `leaf`; its payload fields, bounds and links are the caller's.
void setLeafCounts(NodeRecord& r, const LeafData& leaf, std::uint16_t flags);
std::vector<std::uint8_t> encodeInner(const InnerData& inner);

// Where a leaf's streams start in its raw payload, by its vertex count and index
// width: the one layout the builder writes, the readers check and the codecs code.
struct LeafStreams {
  std::size_t positions = 0, normals = 0, colors = 0, indices = 0;
  std::size_t indexBytes = 2;
};
LeafStreams leafStreams(std::uint32_t vertexCount, bool index32);

// Views into a validated payload (pointers into the caller's bytes).
struct LeafView {
  std::uint32_t vertexCount = 0, indexCount = 0;
  bool strip = false, index32 = false;
  const std::uint64_t* positions = nullptr;
  const std::uint32_t* normals = nullptr;
  const std::uint32_t* colors = nullptr;
  const void* indices = nullptr;
  std::size_t positionsOffset = 0, normalsOffset = 0, colorsOffset = 0, indicesOffset = 0;
  // Coarser levels: triangle lists in the same index type, lodFirstIndex[l] indices
  // past indicesOffset, lodError[l] in leaf-grid steps (NodeRecord::lodError).
  std::uint32_t lodCount = 0;
  std::uint32_t lodFirstIndex[kMaxLeafLods] = {0, 0, 0}, lodIndexCount[kMaxLeafLods] = {0, 0, 0};
  float lodError[kMaxLeafLods] = {0.0f, 0.0f, 0.0f};
  float lodEdge[kMaxLeafLods] = {0.0f, 0.0f, 0.0f};  // mean edge length, leaf-grid steps (found on load, not stored)
  std::uint32_t lodTriangles(int l) const { return lodIndexCount[l] / 3; }

  // Index k of the stream (strip restarts as kStripRestart32, whatever the width).
  std::uint32_t index(std::size_t k) const {
    const auto* p = static_cast<const std::uint8_t*>(indices);
    if (index32) {
      std::uint32_t x;
      std::memcpy(&x, p + k * 4, 4);
      return x;
    }
    std::uint16_t s;
    std::memcpy(&s, p + k * 2, 2);
    return s == kStripRestart16 ? kStripRestart32 : s;
  }
  // The leaf at `level` (0: itself; l: its coarser level l - 1, a list) as a view of
  // its own: its indices start at the level's.
  LeafView level(int l) const {
    if (l == 0) return *this;
    LeafView v = *this;
    v.strip = false;
    v.indices = static_cast<const std::uint8_t*>(indices) + std::size_t(lodFirstIndex[l - 1]) * (index32 ? 4 : 2);
    v.indexCount = lodIndexCount[l - 1];
    v.lodCount = 0;
    return v;
  }
  // Where `level`'s indices start in the whole stream.
  std::uint32_t levelFirstIndex(int l) const { return l ? lodFirstIndex[l - 1] : 0; }
};
struct VoxelStreams {
  std::uint32_t count = 0;
  std::size_t positionsOffset = 0, normalsOffset = 0, frontOffset = 0, backOffset = 0;  // K2: front = colours
};
struct InnerView {
  VoxelStreams cls[3];
};

// A record's leaf-level fields: the indices they add to the payload, and whether any
// is set (version 1 files and inner nodes have none).
inline std::uint64_t leafLevelIndices(const NodeRecord& r) {
  std::uint64_t n = 0;
  for (std::uint32_t c : r.lodIndexCount) n += c;
  return n;
}
inline bool hasLeafLevelFields(const NodeRecord& r) {
  for (int l = 0; l < kMaxLeafLods; ++l)
    if (r.lodIndexCount[l] != 0 || r.lodError[l] != 0.0f) return true;
  return false;
}

// Checks size, CRC, header against the record, and every index below vertexCount.
// Returns an empty string when the payload can be used, else what is wrong. A
// compressed record's payload (kNodeZstd) is given raw, after unpackPayload
// (PayloadCompression.h), which checked its stored size and CRC.
std::string validateLeafPayload(const NodeRecord& r, const std::uint8_t* bytes, std::size_t size, LeafView* out);
std::string validateInnerPayload(const NodeRecord& r, const std::uint8_t* bytes, std::size_t size, InnerView* out);
// Either, by the record's leaf flag.
std::string validatePayload(const NodeRecord& r, const std::uint8_t* bytes, std::size_t size);

// Exact payload sizes, for both sides; a leaf's `indices` counts its levels' too.
std::size_t leafPayloadBytes(std::uint32_t vertices, std::uint32_t indices, bool index32);
std::size_t innerPayloadBytes(std::uint32_t k1a, std::uint32_t k1b, std::uint32_t k2);
// The raw payload's size by the record's counts (its payloadBytes unless it is
// compressed); 0 when the counts overflow.
std::uint64_t rawPayloadBytes(const NodeRecord& r);

}  // namespace fv
