#include <fv/io/Forest.h>

#include <fv/core/Error.h>
#include <fv/core/ReadFile.h>
#include <fv/format/Checksum.h>
#include <fv/format/ForestFiles.h>

#include <atomic>
#include <cstring>

namespace fv {

std::shared_ptr<Forest> Forest::open(std::unique_ptr<DataSource> source) {
  static std::atomic<std::uint32_t> nextId{1};
  std::shared_ptr<Forest> f(new Forest());
  f->mId = nextId++;
  std::vector<std::uint8_t> bytes;
  std::string error;
  if (!source->readAll(kManifestName, bytes, &error, kMaxTextInputBytes)) {
    // Only a missing manifest is a hint of a forest not (yet) all there.
    const bool missing = error.find("no such file") != std::string::npos || error.find("No such file") != std::string::npos;
    throw Error(missing ? error + " (not a complete forest?)" : error);
  }
  f->mManifest = manifestFromJson(std::string(bytes.begin(), bytes.end()), source->location() + "/" + kManifestName);
  for (const TreeInfo& t : f->mManifest.trees) {
    if (!source->readAll(t.idxFile, bytes, &error, t.idxBytes)) throw Error(error);  // a server's endless body ends
    const std::string name = source->location() + "/" + t.idxFile;
    if (bytes.size() != t.idxBytes || crc32c(bytes.data(), bytes.size()) != t.idxCrc32c)
      throw errorInFile(name, "does not match forest.json (size or checksum)");
    TreeIndex ti = parseIndex(bytes.data(), bytes.size(), name);
    if (const std::string what = manifestDisagreement(t, ti); !what.empty())
      throw errorInFile(name, "disagrees with forest.json (" + what + ")");
    // The data file's header (a tree without nodes too), and its last byte where
    // forest.json puts it: a file cut short or of another tree is an error now, not
    // a node skipped at a time.
    const std::string dat = source->location() + "/" + t.datFile;
    DataHeader h{};
    if (t.datBytes < sizeof h) throw errorInFile(dat, "forest.json gives it no room for its header");
    if (!source->read(t.datFile, 0, sizeof h, bytes, &error)) throw Error(error);
    std::memcpy(&h, bytes.data(), sizeof h);
    if (!validDataHeader(h, t.index)) throw errorAtByte(dat, 0, "bad data header");
    if (!source->read(t.datFile, t.datBytes - 1, 1, bytes, &error))
      throw Error(error + " (forest.json says " + std::to_string(t.datBytes) + " bytes)");
    // Nor longer than that (another tree's file, or one appended to), as fv-info says.
    if (source->read(t.datFile, t.datBytes, 1, bytes, &error))
      throw errorInFile(dat, "is longer than the " + std::to_string(t.datBytes) + " bytes forest.json says");
    f->mTrees.push_back(std::move(ti));
  }
  f->mSource = std::move(source);
  return f;
}

std::shared_ptr<Forest> Forest::openLocal(const std::string& directory) { return open(openLocalDataSource(directory)); }

void Forest::verifyPayloads(const std::function<void(std::uint64_t, std::uint64_t)>& progress) const {
  fv::verifyPayloads(
      mTrees,
      [&](std::uint32_t tree, std::uint64_t offset, std::vector<std::uint8_t>& out) {
        const std::string& file = mManifest.trees[tree].datFile;
        std::string error;
        const std::size_t size = out.size();
        if (!mSource->read(file, offset, size, out, &error)) throw Error(error);
        return mSource->location() + "/" + file;
      },
      progress);
}

std::uint64_t Forest::repositoryBytes() const {
  std::uint64_t s = 0;
  for (const auto& t : mManifest.trees) s += t.idxBytes + t.datBytes;
  return s;
}

}  // namespace fv
