#pragma once
// The on-disk forest (NAME.fvf/): forest.json, and per tree a fixed-record index
// (tree-K.idx, read whole and kept in RAM) and a payload repository (tree-K.dat).
// Everything little-endian. Node records are written level by level, and in Morton
// order of their centres within a level (paper §4.2), so siblings and neighbours sit
// together on disk. Nothing in a payload is trusted before its record's size, counts
// and CRC have been checked (PayloadCodec.h).

#include <cstddef>
#include <cstdint>

namespace fv {

inline constexpr char kIndexMagic[8] = {'F', 'V', 'I', 'D', 'X', '\r', '\n', 0x1A};
inline constexpr char kDataMagic[8] = {'F', 'V', 'D', 'A', 'T', '\r', '\n', 0x1A};
// 2: leaves may carry coarser levels (NodeRecord::lodIndexCount). Version 1 files,
// where those fields are zero, are read as they are.
// 3: payloads may be zstd-compressed (kNodeZstd). Version 1 and 2 files have none.
// 4: leaves may be coded by meshoptimizer's codecs before zstd (kNodeMeshCoded).
inline constexpr std::uint32_t kFormatVersion = 4;
inline constexpr std::uint32_t kOldestFormatVersion = 1;
inline constexpr int kMaxLeafLods = 3;
inline constexpr std::uint32_t kNoNode = 0xFFFFFFFFu;

// Primitive classes, in the order of NodeRecord::count and of inner payload sections.
enum class PrimClass : int {
  K1a = 0,   // flat two-sided Lambert, normal = mean sampled normal
  K1b = 1,   // flat two-sided Lambert, normal from PCA of hit positions
  K2 = 2,    // six view-direction control points of colour and normal
  Triangle = 3,
  Count = 4
};

enum NodeFlags : std::uint16_t {
  kNodeLeaf = 1u << 0,         // payload holds triangles, no children
  kNodeStrip = 1u << 1,        // leaf indices are one strip with 0xFFFF restarts
  kNodeIndex32 = 1u << 2,      // leaf indices are 32-bit (more than 65535 vertices)
  // The payload as stored is one zstd frame of the payload PayloadCodec.h lays out
  // (its size known from the record's counts: rawPayloadBytes), zero-padded to a
  // multiple of 8; payloadBytes and payloadCrc are the stored bytes' (version 3).
  kNodeZstd = 1u << 3,
  // With kNodeZstd, a leaf's: before compression each of its streams (positions,
  // normals, colours, indices with the padding) was laid out as byte planes, all
  // first bytes, then all second bytes and so on, which compresses a fifth smaller.
  kNodePlanes = 1u << 4,
  // With kNodeZstd, a leaf's, not with kNodePlanes: the frame holds its streams coded
  // by meshoptimizer's vertex and index codecs (LeafMeshCoding.h), at most its raw
  // size (version 4).
  kNodeMeshCoded = 1u << 5,
};

// tree-K.idx starts with this header, followed by nodeCount NodeRecords.
struct IndexHeader {
  char magic[8];              // kIndexMagic
  std::uint32_t version;      // kFormatVersion
  std::uint32_t headerBytes;  // sizeof(IndexHeader)
  std::uint32_t recordBytes;  // sizeof(NodeRecord)
  std::uint32_t treeIndex;    // K of tree-K
  std::uint32_t nodeCount;    // records that follow; node 0 is the root
  std::uint32_t levelCount;   // depth of the deepest leaf + 1
  double origin[3];           // world position all coordinates of this tree are relative to
  double quantStep;           // leaf vertex grid step (world units): positions are integers times this
  std::uint64_t dataBytes;    // exact size of tree-K.dat
  std::uint32_t reserved[13];  // zero
  std::uint32_t headerCrc;     // crc32c of the bytes before this field
};
static_assert(sizeof(IndexHeader) == 128);

struct NodeRecord {
  float boundsMin[3];            // tight bounds of the node's geometry, relative to the tree origin
  float boundsMax[3];
  float voxelSize;               // inner: side of one cubical voxel; leaf: 0
  std::uint32_t child[2];        // record indices of the children (kNoNode for none)
  std::uint32_t parent;          // record index of the parent (kNoNode for the root)
  std::uint64_t payloadOffset;   // byte offset of the payload in tree-K.dat
  std::uint32_t payloadBytes;    // payload size in bytes, as stored (compressed, with kNodeZstd)
  std::uint32_t payloadCrc;      // crc32c of the payload as stored
  std::uint32_t count[4];        // primitives per PrimClass (K1a, K1b, K2 voxels; triangles)
  std::uint32_t vertexCount;     // leaf: vertices; inner: 0
  std::uint32_t indexCount;      // leaf: indices (list or strip); inner: 0
  std::uint16_t level;           // depth, root 0
  std::uint16_t flags;           // NodeFlags
  // Leaf: its coarser levels (fv/build/LeafSimplifier.h), triangle lists after its own
  // indices in the payload, in the same index type; 0: none (and for inner nodes).
  std::uint32_t lodIndexCount[kMaxLeafLods];
  float lodError[kMaxLeafLods];  // each level's deviation from the leaf (meshopt_simplify's estimate), in leaf-grid steps
  std::uint32_t recordCrc;       // crc32c of the bytes before this field
};
static_assert(sizeof(NodeRecord) == 112);
static_assert(alignof(NodeRecord) == 8);

// tree-K.dat starts with this header; payloads follow, 8-byte aligned.
struct DataHeader {
  char magic[8];              // kDataMagic
  std::uint32_t version;      // kFormatVersion
  std::uint32_t treeIndex;    // K of tree-K
  std::uint32_t reserved[7];  // zero
  std::uint32_t headerCrc;    // crc32c of the bytes before this field
};
static_assert(sizeof(DataHeader) == 48);

inline constexpr std::uint64_t kPayloadAlignment = 8;

}  // namespace fv
