#include <fv/format/ForestFiles.h>

#include <fv/core/Error.h>
#include <fv/core/ReadFile.h>
#include <fv/format/Checksum.h>
#include <fv/format/PayloadCodec.h>
#include <fv/format/PayloadCompression.h>

#include <fcntl.h>
#include <unistd.h>

#include <cstring>
#include <fstream>

namespace fv {
namespace {

std::vector<std::uint8_t> readWhole(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) throw errorInFile(p.string(), "cannot open");
  f.seekg(0, std::ios::end);
  const auto n = static_cast<std::size_t>(f.tellg());
  f.seekg(0);
  std::vector<std::uint8_t> b(n);
  f.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(n));
  if (!f) throw errorInFile(p.string(), "read failed");
  return b;
}

void preadAll(int fd, void* out, std::size_t n, std::uint64_t offset, const std::string& name) {
  auto* p = static_cast<char*>(out);
  std::size_t done = 0;
  while (done < n) {
    const ssize_t r = ::pread(fd, p + done, n - done, static_cast<off_t>(offset + done));
    if (r <= 0) throw errorAtByte(name, offset + done, r == 0 ? "unexpected end of file" : lastSystemError());
    done += static_cast<std::size_t>(r);
  }
}

DataHeader dataHeader(std::uint32_t tree, std::uint32_t version) {
  DataHeader h{};
  std::memcpy(h.magic, kDataMagic, sizeof h.magic);
  h.version = version;
  h.treeIndex = tree;
  h.headerCrc = dataHeaderChecksum(h);
  return h;
}

// One tree's data file, open: its header is checked when it is opened.
struct DataFile {
  int fd = -1;
  std::uint32_t tree = 0;
  std::string path;
  DataFile() = default;
  DataFile(const DataFile&) = delete;
  DataFile& operator=(const DataFile&) = delete;
  ~DataFile() { close(); }
  void close() {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
  void open(const LocalForest& f, std::uint32_t k) {
    close();
    path = (f.dir / f.manifest.trees.at(k).datFile).string();
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    tree = k;
    if (fd < 0) throw errorInFile(path, "cannot open");
    DataHeader h;
    preadAll(fd, &h, sizeof h, 0, path);
    if (!validDataHeader(h, k)) throw errorAtByte(path, 0, "bad data header");
  }
};

}  // namespace

void checkLocalDataHeader(const LocalForest& forest, std::uint32_t tree) { DataFile().open(forest, tree); }

std::string treeIndexName(std::uint32_t tree) { return "tree-" + std::to_string(tree) + ".idx"; }
std::string treeDataName(std::uint32_t tree) { return "tree-" + std::to_string(tree) + ".dat"; }

TreeWriter::TreeWriter(const std::filesystem::path& dir, std::uint32_t tree)
    : mDir(dir), mTree(tree), mData(dir / treeDataName(tree)) {
  const DataHeader h = dataHeader(tree, kFormatVersion);  // the version set at finish()
  mData.write(&h, sizeof h);
}

std::uint64_t TreeWriter::append(const std::vector<std::uint8_t>& payload) {
  if (payload.size() % kPayloadAlignment != 0) throw Error("payload size not a multiple of 8");
  const std::uint64_t at = mData.size();
  mData.write(payload.data(), payload.size());
  return at;
}

void TreeWriter::finish(TreeIndex& index, TreeInfo& info) {
  index.header.treeIndex = mTree;
  index.header.dataBytes = mData.size();
  const std::vector<std::uint8_t> idx = serializeIndex(index);
  // The data file says the index's version: its header was written before anything
  // said which payloads it would hold.
  const DataHeader h = dataHeader(mTree, index.header.version);
  mData.writeAt(0, &h, sizeof h);
  mData.commit();
  writeFileAtomically(mDir / treeIndexName(mTree), std::string(idx.begin(), idx.end()));
  info.index = mTree;
  info.idxFile = treeIndexName(mTree);
  info.datFile = treeDataName(mTree);
  info.idxBytes = idx.size();
  info.datBytes = index.header.dataBytes;
  info.idxCrc32c = crc32c(idx.data(), idx.size());
}

std::uint64_t LocalForest::totalBytes() const {
  std::uint64_t s = 0;
  for (const auto& t : manifest.trees) s += t.idxBytes + t.datBytes;
  return s;
}

LocalForest openLocalForest(const std::filesystem::path& dir) {
  LocalForest f;
  f.dir = dir;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) throw errorInFile(dir.string(), "not a forest directory");
  f.manifest = readManifest(dir);
  for (const TreeInfo& t : f.manifest.trees) {
    const auto idxPath = dir / t.idxFile, datPath = dir / t.datFile;
    const std::uint64_t datSize = regularFileSize(datPath);
    if (datSize != t.datBytes)
      throw errorInFile(datPath.string(), std::to_string(datSize) + " bytes, forest.json says " + std::to_string(t.datBytes));
    const std::uint64_t idxSize = regularFileSize(idxPath);
    if (idxSize != t.idxBytes)
      throw errorInFile(idxPath.string(), std::to_string(idxSize) + " bytes, forest.json says " + std::to_string(t.idxBytes));
    const std::vector<std::uint8_t> idx = readWhole(idxPath);
    if (idx.size() != t.idxBytes)
      throw errorInFile(idxPath.string(), std::to_string(idx.size()) + " bytes, forest.json says " + std::to_string(t.idxBytes));
    if (crc32c(idx.data(), idx.size()) != t.idxCrc32c) throw errorInFile(idxPath.string(), "checksum mismatch with forest.json");
    TreeIndex ti = parseIndex(idx.data(), idx.size(), idxPath.string());
    if (const std::string what = manifestDisagreement(t, ti); !what.empty())
      throw errorInFile(idxPath.string(), "disagrees with forest.json (" + what + ")");
    f.trees.push_back(std::move(ti));
  }
  // The data files' headers too (48 bytes each): a reader that then reads payloads
  // by their records (fv-raster) never looked at them.
  for (std::uint32_t t = 0; t < f.trees.size(); ++t) checkLocalDataHeader(f, t);
  return f;
}

std::string readLocalPayload(const LocalForest& forest, std::uint32_t tree, std::uint32_t node,
                             std::vector<std::uint8_t>& out) {
  const NodeRecord& r = forest.trees.at(tree).nodes.at(node);
  const auto path = forest.dir / forest.manifest.trees[tree].datFile;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return "cannot open " + path.string();
  out.resize(r.payloadBytes);
  try {
    preadAll(fd, out.data(), out.size(), r.payloadOffset, path.string());
  } catch (const Error& e) {
    ::close(fd);
    return e.what();
  }
  ::close(fd);
  if (std::string why = unpackPayload(r, out); !why.empty()) return why;
  return validatePayload(r, out.data(), out.size());
}

void verifyPayloads(const std::vector<TreeIndex>& trees, const PayloadReader& read,
                    const std::function<void(std::uint64_t, std::uint64_t)>& progress) {
  std::uint64_t total = 0, done = 0;
  for (const auto& t : trees) total += t.nodes.size();
  std::vector<std::uint8_t> buf;
  for (std::uint32_t k = 0; k < trees.size(); ++k) {
    // Payloads in file order: one sequential pass.
    const TreeIndex& ti = trees[k];
    for (std::uint32_t n = 0; n < ti.nodes.size(); ++n) {
      const NodeRecord& r = ti.nodes[n];
      buf.resize(r.payloadBytes);
      std::string where;
      try {
        where = read(k, r.payloadOffset, buf);
      } catch (const Error& e) {
        throw Error(std::string(e.what()) + " (tree " + std::to_string(k) + " node " + std::to_string(n) + ")");
      }
      std::string why = unpackPayload(r, buf);
      if (why.empty()) why = validatePayload(r, buf.data(), buf.size());
      if (!why.empty())
        throw Error(where + ": tree " + std::to_string(k) + " node " + std::to_string(n) + ": " + why);
      if (progress && (++done % 256 == 0)) progress(done, total);
    }
  }
  if (progress) progress(total, total);
}

void verifyLocalForest(const LocalForest& f, const std::function<void(std::uint64_t, std::uint64_t)>& progress) {
  // One data file open at a time (a forest may have more trees than a process has
  // descriptors), each opened once. Every header, a tree's without nodes too, was
  // checked by openLocalForest.
  DataFile file;
  const auto openTree = [&](std::uint32_t k) {
    if (file.fd < 0 || file.tree != k) file.open(f, k);
  };
  verifyPayloads(
      f.trees,
      [&](std::uint32_t k, std::uint64_t offset, std::vector<std::uint8_t>& out) {
        openTree(k);
        preadAll(file.fd, out.data(), out.size(), offset, file.path);
        return file.path;
      },
      progress);
}

}  // namespace fv
