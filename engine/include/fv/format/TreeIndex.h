#pragma once
// tree-K.idx in memory: the header and every node record, checked on load — header
// and record checksums, then every structural invariant (child links and levels,
// parents, boxes nested, payload ranges inside tree-K.dat, sizes matching counts).
// A failure names the node.

#include <fv/format/ForestFormat.h>
#include <fv/format/ForestManifest.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace fv {

struct TreeIndex {
  IndexHeader header{};
  std::vector<NodeRecord> nodes;

  bool isLeaf(std::uint32_t i) const { return nodes[i].flags & kNodeLeaf; }
};

// The oldest format version that holds every record of `index`: 4 with a mesh-coded
// leaf, 3 with a compressed payload, else 2. Written as the files' version, so a
// forest an earlier release could read (a raw one, say) stays readable by it.
std::uint32_t oldestFormatVersionFor(const TreeIndex& index);
// Fills magic, version (oldestFormatVersionFor), sizes and every CRC, then
// serializes header and records.
std::vector<std::uint8_t> serializeIndex(TreeIndex& index);

// Parses and checks; throws fv::Error ("NAME: node N: what") on the first problem.
TreeIndex parseIndex(const std::uint8_t* bytes, std::size_t size, const std::string& name);

// What forest.json says of a tree that its (checksummed) index disagrees with, or ""
// when nothing: tree number, data size, nodes, levels, origin, quantization step,
// and the leaves, triangles and voxels its records add up to. forest.json carries
// its own checksum, so one edited with the checksum recomputed passed before.
std::string manifestDisagreement(const TreeInfo& tree, const TreeIndex& index);

// The record CRC as stored (over the bytes before recordCrc).
std::uint32_t recordChecksum(const NodeRecord& r);
std::uint32_t indexHeaderChecksum(const IndexHeader& h);
std::uint32_t dataHeaderChecksum(const DataHeader& h);
// A tree's data file header as tree `tree` of a forest of a readable format wrote it.
bool validDataHeader(const DataHeader& h, std::uint32_t tree);

}  // namespace fv
