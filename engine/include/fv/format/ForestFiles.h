#pragma once
// A forest on a local disk: writing a tree's two files (builder), and opening and
// verifying a whole forest (fv-info, tests). The renderer reads through fv::io's
// DataSource instead, with the same parsing and validation.

#include <fv/core/AtomicFile.h>
#include <fv/format/ForestManifest.h>
#include <fv/format/TreeIndex.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace fv {

std::string treeIndexName(std::uint32_t tree);  // "tree-K.idx"
std::string treeDataName(std::uint32_t tree);   // "tree-K.dat"

// Appends payloads to tree-K.dat in the order given, then writes tree-K.idx. Both
// files appear under their names only at finish().
class TreeWriter {
 public:
  TreeWriter(const std::filesystem::path& dir, std::uint32_t tree);
  // Appends a payload (its size a multiple of 8) and returns its offset; payloads
  // must be appended in record order.
  std::uint64_t append(const std::vector<std::uint8_t>& payload);
  std::uint64_t bytes() const { return mData.size(); }
  // Sets the index header's dataBytes, writes the index, commits both files and
  // records names, sizes and the index CRC in `info`.
  void finish(TreeIndex& index, TreeInfo& info);

 private:
  std::filesystem::path mDir;
  std::uint32_t mTree;
  AtomicFile mData;
};

struct LocalForest {
  std::filesystem::path dir;
  ForestManifest manifest;
  std::vector<TreeIndex> trees;
  std::uint64_t totalBytes() const;
};

// Reads forest.json and every index, checking sizes, CRCs and structure, and every
// data file's header (not the payloads). Throws fv::Error naming the file (and node) on the first problem.
LocalForest openLocalForest(const std::filesystem::path& dir);

// Checks tree `tree`'s data file header (magic, version, tree number, CRC); throws
// fv::Error naming the file.
void checkLocalDataHeader(const LocalForest& forest, std::uint32_t tree);
// Reads one payload and validates it against its record; returns "" or what is wrong.
std::string readLocalPayload(const LocalForest& forest, std::uint32_t tree, std::uint32_t node,
                             std::vector<std::uint8_t>& out);

// Reads a payload of `tree` at `offset` into `out` (sized to it), returning the
// file's name for messages; throws fv::Error when the read fails.
using PayloadReader = std::function<std::string(std::uint32_t tree, std::uint64_t offset, std::vector<std::uint8_t>& out)>;

// Every payload of every tree, read by `read` in file order and checked against its
// record. `progress(done, total)` is called now and then. Throws fv::Error on the
// first failure, naming the file, tree and node. The forest's own storage is the
// caller's (local files below, a DataSource for fv::Forest::verifyPayloads).
void verifyPayloads(const std::vector<TreeIndex>& trees, const PayloadReader& read,
                    const std::function<void(std::uint64_t, std::uint64_t)>& progress = {});

// The data headers and every payload of a forest openLocalForest opened (its indices
// are not read again). `progress(done, total)` is called now and then. Throws
// fv::Error on the first failure, naming tree and node.
void verifyLocalForest(const LocalForest& forest,
                       const std::function<void(std::uint64_t, std::uint64_t)>& progress = {});

}  // namespace fv
