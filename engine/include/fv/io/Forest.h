#pragma once
// A forest opened for rendering: its manifest and every tree's index, read whole
// through a DataSource and checked (fv/format). Payloads are read later, on demand,
// by the fetch queue. Shared by every instance of the forest in a scene.

#include <fv/format/ForestManifest.h>
#include <fv/format/TreeIndex.h>
#include <fv/io/DataSource.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace fv {

class Forest {
 public:
  // Throws fv::Error naming the file (and node) when the forest does not load.
  static std::shared_ptr<Forest> open(std::unique_ptr<DataSource> source);
  static std::shared_ptr<Forest> openLocal(const std::string& directory);

  std::uint32_t id() const { return mId; }  // unique per opened forest, for cache keys
  const ForestManifest& manifest() const { return mManifest; }
  const std::vector<TreeIndex>& trees() const { return mTrees; }
  DataSource& source() const { return *mSource; }
  std::uint64_t repositoryBytes() const;
  // Reads every payload through the source and checks it against its record (what
  // fv-info --verify does, for a forest on a server too); every data file's header
  // was checked by open(). Throws fv::Error naming the file, tree and node.
  void verifyPayloads(const std::function<void(std::uint64_t, std::uint64_t)>& progress = {}) const;

 private:
  Forest() = default;
  std::uint32_t mId = 0;
  ForestManifest mManifest;
  std::vector<TreeIndex> mTrees;
  std::unique_ptr<DataSource> mSource;
};

}  // namespace fv
