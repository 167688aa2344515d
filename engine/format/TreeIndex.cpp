#include <fv/format/TreeIndex.h>

#include <fv/core/Error.h>
#include <fv/format/Checksum.h>
#include <fv/format/PayloadCodec.h>
#include <fv/format/PayloadCompression.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace fv {

std::uint32_t recordChecksum(const NodeRecord& r) { return crc32c(&r, offsetof(NodeRecord, recordCrc)); }
std::uint32_t indexHeaderChecksum(const IndexHeader& h) { return crc32c(&h, offsetof(IndexHeader, headerCrc)); }
std::uint32_t dataHeaderChecksum(const DataHeader& h) { return crc32c(&h, offsetof(DataHeader, headerCrc)); }

bool validDataHeader(const DataHeader& h, std::uint32_t tree) {
  return std::memcmp(h.magic, kDataMagic, sizeof h.magic) == 0 && h.version >= kOldestFormatVersion &&
         h.version <= kFormatVersion && h.treeIndex == tree && h.headerCrc == dataHeaderChecksum(h);
}

std::uint32_t oldestFormatVersionFor(const TreeIndex& index) {
  std::uint32_t v = 2;  // leaf levels are written whether or not a leaf has any
  for (const NodeRecord& r : index.nodes) {
    if (r.flags & kNodeMeshCoded) return 4;
    if (r.flags & kNodeZstd) v = 3;
  }
  return v;
}

std::vector<std::uint8_t> serializeIndex(TreeIndex& index) {
  IndexHeader& h = index.header;
  std::memcpy(h.magic, kIndexMagic, sizeof h.magic);
  h.version = oldestFormatVersionFor(index);
  h.headerBytes = sizeof(IndexHeader);
  h.recordBytes = sizeof(NodeRecord);
  h.nodeCount = static_cast<std::uint32_t>(index.nodes.size());
  h.headerCrc = indexHeaderChecksum(h);
  std::vector<std::uint8_t> out(sizeof(IndexHeader) + index.nodes.size() * sizeof(NodeRecord));
  std::memcpy(out.data(), &h, sizeof h);
  for (std::size_t i = 0; i < index.nodes.size(); ++i) {
    index.nodes[i].recordCrc = recordChecksum(index.nodes[i]);
    std::memcpy(out.data() + sizeof h + i * sizeof(NodeRecord), &index.nodes[i], sizeof(NodeRecord));
  }
  return out;
}

namespace {

[[noreturn]] void nodeError(const std::string& name, std::uint32_t node, const std::string& what) {
  throw Error(name + ": node " + std::to_string(node) + ": " + what);
}

bool finiteBox(const NodeRecord& r) {
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(r.boundsMin[a]) || !std::isfinite(r.boundsMax[a]) || r.boundsMin[a] > r.boundsMax[a]) return false;
  return true;
}

}  // namespace

TreeIndex parseIndex(const std::uint8_t* bytes, std::size_t size, const std::string& name) {
  TreeIndex t;
  if (size < sizeof(IndexHeader)) throw errorAtByte(name, 0, "truncated index header");
  std::memcpy(&t.header, bytes, sizeof(IndexHeader));
  const IndexHeader& h = t.header;
  if (std::memcmp(h.magic, kIndexMagic, sizeof h.magic) != 0) throw errorAtByte(name, 0, "not a farvoxels index (bad magic)");
  if (h.version < kOldestFormatVersion || h.version > kFormatVersion) throw errorAtByte(name, 8, "unsupported index version " + std::to_string(h.version));
  if (h.headerCrc != indexHeaderChecksum(h)) throw errorAtByte(name, offsetof(IndexHeader, headerCrc), "index header checksum mismatch");
  if (h.headerBytes != sizeof(IndexHeader) || h.recordBytes != sizeof(NodeRecord))
    throw errorAtByte(name, 12, "unexpected index record layout");
  if (size != sizeof(IndexHeader) + std::uint64_t(h.nodeCount) * sizeof(NodeRecord))
    throw errorInFile(name, "index is " + std::to_string(size) + " bytes, header promises " + std::to_string(h.nodeCount) +
                                " records");
  if (!(h.quantStep > 0.0) || !std::isfinite(h.quantStep)) throw errorAtByte(name, offsetof(IndexHeader, quantStep), "bad quantization step");
  if (h.nodeCount == 0) {
    if (h.dataBytes != sizeof(DataHeader)) throw errorInFile(name, "empty tree with data");
    return t;
  }
  t.nodes.resize(h.nodeCount);
  std::memcpy(t.nodes.data(), bytes + sizeof(IndexHeader), std::size_t(h.nodeCount) * sizeof(NodeRecord));

  std::uint32_t maxLevel = 0;
  std::vector<std::uint8_t> referenced(h.nodeCount, 0);
  for (std::uint32_t i = 0; i < h.nodeCount; ++i) {
    const NodeRecord& r = t.nodes[i];
    if (r.recordCrc != recordChecksum(r)) nodeError(name, i, "record checksum mismatch");
    if (!finiteBox(r)) nodeError(name, i, "bounds are not a finite box");
    if (i == 0 ? (r.parent != kNoNode || r.level != 0) : (r.parent >= h.nodeCount))
      nodeError(name, i, "bad parent link");
    if (i > 0 && r.level < t.nodes[i - 1].level) nodeError(name, i, "records are not in level order");
    maxLevel = std::max<std::uint32_t>(maxLevel, r.level);
    const bool leaf = r.flags & kNodeLeaf;
    if (r.flags & ~std::uint16_t(kNodeLeaf | kNodeStrip | kNodeIndex32 | kNodeZstd | kNodePlanes | kNodeMeshCoded))
      nodeError(name, i, "unknown flags");
    if ((r.flags & kNodePlanes) && !((r.flags & kNodeZstd) && (r.flags & kNodeLeaf)))
      nodeError(name, i, "byte planes in a payload that is not a compressed leaf's");
    if ((r.flags & kNodeMeshCoded) && (!((r.flags & kNodeZstd) && (r.flags & kNodeLeaf)) || (r.flags & kNodePlanes)))
      nodeError(name, i, "mesh coding in a payload that is not a compressed leaf's, or with byte planes");
    if (h.version < 3 && (r.flags & kNodeZstd)) nodeError(name, i, "a compressed payload in a version " + std::to_string(h.version) + " index");
    if (h.version < 4 && (r.flags & kNodeMeshCoded)) nodeError(name, i, "a mesh-coded leaf in a version " + std::to_string(h.version) + " index");
    // A compressed payload's raw size comes from the counts, checked below as a raw
    // one's; what is stored is a padded frame, smaller by a bounded factor.
    const bool compressed = r.flags & kNodeZstd;
    const auto sizeDisagrees = [&](std::uint64_t raw) {
      if (!compressed) return r.payloadBytes != raw;
      return raw == 0 || raw > 0xFFFFFFFFull || r.payloadBytes == 0 || r.payloadBytes % kPayloadAlignment != 0 ||
             r.payloadBytes >= raw || raw > kMaxCompressionRatio * r.payloadBytes;
    };
    // Payloads follow the data header back to back in record order (their sizes are
    // multiples of 8), so every byte of tree-K.dat is under some checksum.
    const std::uint64_t expected = i == 0 ? sizeof(DataHeader) : t.nodes[i - 1].payloadOffset + t.nodes[i - 1].payloadBytes;
    if (r.payloadOffset != expected || r.payloadOffset + r.payloadBytes > h.dataBytes)
      nodeError(name, i, "payload range not where the previous one ends");
    // Version 1 had these fields reserved, zero.
    if (h.version < 2 && hasLeafLevelFields(r)) nodeError(name, i, "leaf levels in a version 1 index");
    if (leaf) {
      if (r.child[0] != kNoNode || r.child[1] != kNoNode) nodeError(name, i, "leaf with children");
      if (r.count[0] || r.count[1] || r.count[2]) nodeError(name, i, "leaf with voxels");
      const std::uint64_t indices = r.indexCount + leafLevelIndices(r);
      if (indices > 0xFFFFFFFFull || sizeDisagrees(leafPayloadBytes(r.vertexCount, static_cast<std::uint32_t>(indices), r.flags & kNodeIndex32)))
        nodeError(name, i, "payload size does not match vertex and index counts");
      if (r.voxelSize != 0.0f) nodeError(name, i, "leaf with a voxel size");
    } else {
      if (r.child[0] == kNoNode) nodeError(name, i, "inner node without children");
      if (r.count[3] || r.vertexCount || r.indexCount || (r.flags & (kNodeStrip | kNodeIndex32)) || hasLeafLevelFields(r))
        nodeError(name, i, "inner node with triangles");
      if (sizeDisagrees(innerPayloadBytes(r.count[0], r.count[1], r.count[2])))
        nodeError(name, i, "payload size does not match voxel counts");
      if (!(r.voxelSize > 0.0f) || !std::isfinite(r.voxelSize)) nodeError(name, i, "bad voxel size");
      for (int c = 0; c < 2; ++c) {
        const std::uint32_t k = r.child[c];
        if (k == kNoNode) continue;
        if (k <= i || k >= h.nodeCount) nodeError(name, i, "child index out of range");
        if (referenced[k]++) nodeError(name, i, "child " + std::to_string(k) + " has two parents");
        const NodeRecord& ch = t.nodes[k];
        if (ch.parent != i) nodeError(name, k, "parent link does not match its parent's child link");
        if (ch.level != r.level + 1) nodeError(name, k, "level is not its parent's plus one");
        // Children lie inside their parent, up to float rounding of the clip.
        for (int a = 0; a < 3; ++a) {
          const float slack = 1e-5f * (r.boundsMax[a] - r.boundsMin[a]) + 1e-6f * std::fabs(r.boundsMax[a]) + 1e-30f;
          if (ch.boundsMin[a] < r.boundsMin[a] - slack || ch.boundsMax[a] > r.boundsMax[a] + slack)
            nodeError(name, k, "box not inside its parent's");
        }
      }
      if (r.child[1] != kNoNode && r.child[1] == r.child[0]) nodeError(name, i, "both children are the same node");
    }
  }
  for (std::uint32_t i = 1; i < h.nodeCount; ++i)
    if (!referenced[i]) nodeError(name, i, "not reachable from the root");
  const NodeRecord& last = t.nodes.back();
  if (last.payloadOffset + last.payloadBytes != h.dataBytes) throw errorInFile(name, "tree data has bytes after the last payload");
  if (maxLevel + 1 != h.levelCount) throw errorInFile(name, "level count " + std::to_string(h.levelCount) + " != deepest level + 1");
  return t;
}

}  // namespace fv

namespace fv {

std::string manifestDisagreement(const TreeInfo& t, const TreeIndex& ti) {
  const IndexHeader& h = ti.header;
  if (h.treeIndex != t.index) return "tree number";
  if (h.dataBytes != t.datBytes) return "data size";
  if (ti.nodes.size() != t.nodes) return "node count";
  if (h.levelCount != t.levels) return "level count";
  if (glm::dvec3(h.origin[0], h.origin[1], h.origin[2]) != t.origin) return "origin";
  if (h.quantStep != t.quantStep) return "quantization step";
  if (!(t.boundsMin.x <= t.boundsMax.x && t.boundsMin.y <= t.boundsMax.y && t.boundsMin.z <= t.boundsMax.z) ||
      !std::isfinite(t.boundsMin.x + t.boundsMin.y + t.boundsMin.z + t.boundsMax.x + t.boundsMax.y + t.boundsMax.z))
    return "bounds";
  // The tree's box is its triangles' box, and its root's (relative to the origin) is
  // the same up to float precision and the leaf grid: a box edited away from it
  // culled the whole tree, silently.
  if (!ti.nodes.empty()) {
    const NodeRecord& root = ti.nodes[0];
    const glm::dvec3 extent = t.boundsMax - t.boundsMin;
    const double slack = 1e-5 * std::max({extent.x, extent.y, extent.z}) + 4.0 * t.quantStep;
    for (int a = 0; a < 3; ++a)
      if (std::fabs(t.origin[a] + root.boundsMin[a] - t.boundsMin[a]) > slack ||
          std::fabs(t.origin[a] + root.boundsMax[a] - t.boundsMax[a]) > slack)
        return "bounds";
  }
  std::uint64_t leaves = 0, triangles = 0, voxels[3] = {0, 0, 0};
  for (const NodeRecord& r : ti.nodes) {
    if (r.flags & kNodeLeaf) {
      ++leaves;
      triangles += r.count[3];
    } else {
      for (int c = 0; c < 3; ++c) voxels[c] += r.count[c];
    }
  }
  if (leaves != t.leaves) return "leaf count";
  if (triangles != t.triangles) return "triangle count";
  for (int c = 0; c < 3; ++c)
    if (voxels[c] != t.voxels[c]) return "voxel count";
  return {};
}

}  // namespace fv
