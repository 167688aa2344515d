#include <fv/build/ForestRepacker.h>

#include <fv/build/ForestOutput.h>
#include <fv/build/TreeBuilder.h>
#include <fv/core/AtomicFile.h>
#include <fv/core/Error.h>
#include <fv/core/ProcessStats.h>
#include <fv/core/ReadFile.h>
#include <fv/core/Text.h>
#include <fv/format/Checksum.h>
#include <fv/format/ForestFiles.h>
#include <fv/format/LeafMeshCoding.h>
#include <fv/format/PayloadCodec.h>
#include <fv/format/PayloadCompression.h>

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace fv {
namespace {

// Nodes repacked at a time: their payloads are held until appended in record order.
constexpr std::size_t kBatch = 256;

// Compression flags a record loses when its payload is stored again.
constexpr std::uint16_t kStorageFlags = kNodeZstd | kNodePlanes | kNodeMeshCoded;

}  // namespace

nlohmann::json repackForest(const fs::path& inputArg, const fs::path& outputArg, const ForestRepackOptions& opt) {
  const double t0 = wallSeconds();
  const fs::path output = resolveForestOutput(outputArg);
  const LocalForest in = openLocalForest(inputArg);  // forest.json, every index and data header, checked
  checkForestOutput(output);
  std::error_code ec;
  // As a build that keeps no triangle: an empty forest never replaces another.
  if (in.trees.empty() && isForestDirectory(output) && !fs::equivalent(in.dir, output, ec))
    throw errorInFile(output.string(), "left as it was: " + inputArg.string() +
                                           " holds no tree, and repacked it would replace this forest with an empty one");
  // The build's report, read before any work: it goes on, with this repack added.
  nlohmann::json build = nlohmann::json::object();
  if (fs::is_regular_file(in.dir / "build.json", ec)) {
    // fv-build's report nests five deep; dump() below would recurse through any depth.
    const std::string text = readSmallFile(in.dir / "build.json");
    const bool deep = jsonNestingDepth(text) > 64;
    build = deep ? nlohmann::json(nullptr) : nlohmann::json::parse(text, nullptr, false);
    if (build.is_discarded() || !build.is_object()) {
      if (opt.warn)
        opt.warn((in.dir / "build.json").string() + (deep ? " nests more than 64 deep" : " does not parse") +
                 ": the new one holds the repack's report only");
      build = nlohmann::json::object();
    }
  }
  const int threads = opt.threads > 0 ? opt.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  removeStaleWorkDirs(output, in.dir);
  ForestWorkDir work(output);
  Progress progress(opt.progress);

  ForestManifest manifest = in.manifest;
  std::uint64_t nodes = 0, leaves = 0, coded = 0, rawBytes = 0;
  for (std::uint32_t t = 0; t < in.trees.size(); ++t) {
    TreeIndex index = in.trees[t];
    TreeWriter writer(work.path(), t);
    const std::size_t count = index.nodes.size();
    progress.phase("repacking tree " + std::to_string(t) + ": " + std::to_string(count) + " nodes", count);
    std::vector<std::vector<std::uint8_t>> payloads(kBatch);
    for (std::size_t first = 0; first < count; first += kBatch) {
      const std::size_t n = std::min(kBatch, count - first);
      tbb::parallel_for(std::size_t(0), n, [&](std::size_t k) {
        if (opt.cancel && opt.cancel->load()) return;
        const auto i = static_cast<std::uint32_t>(first + k);
        NodeRecord& r = index.nodes[i];
        std::vector<std::uint8_t>& payload = payloads[k];
        if (const std::string why = readLocalPayload(in, t, i, payload); !why.empty())
          throw errorInFile((in.dir / in.manifest.trees[t].datFile).string(), "node " + std::to_string(i) + ": " + why);
        r.flags = static_cast<std::uint16_t>(r.flags & ~kStorageFlags);
        if (r.flags & kNodeLeaf) rotateLeafPayloadAsCoded(r, payload);
        if (opt.compression > 0) {
          std::uint16_t how = 0;
          if (std::vector<std::uint8_t> z = compressPayload(r, payload, opt.compression, &how); !z.empty()) {
            payload = std::move(z);
            r.flags |= how;
          }
        }
        r.payloadBytes = static_cast<std::uint32_t>(payload.size());
        r.payloadCrc = crc32c(payload.data(), payload.size());
        progress.advance();
      });
      if (opt.cancel && opt.cancel->load()) throw BuildCancelled{};
      for (std::size_t k = 0; k < n; ++k) {
        NodeRecord& r = index.nodes[first + k];
        r.payloadOffset = writer.append(payloads[k]);
        ++nodes;
        leaves += (r.flags & kNodeLeaf) ? 1 : 0;
        coded += (r.flags & kNodeMeshCoded) ? 1 : 0;
        rawBytes += rawPayloadBytes(r);
      }
    }
    writer.finish(index, manifest.trees[t]);
    progress.done();
  }
  writeFileAtomically(work.pendingManifest(), manifestToJson(manifest));

  std::uint64_t before = in.totalBytes(), after = 0;
  for (const auto& t : manifest.trees) after += t.idxBytes + t.datBytes;
  nlohmann::json r;
  r["input"] = fs::absolute(inputArg).string();
  r["output"] = fs::absolute(output).string();
  r["compression"] = opt.compression;
  r["nodes"] = nodes;
  r["leaves"] = leaves;
  r["leaves_mesh_coded"] = coded;
  r["payload_raw_bytes"] = rawBytes;
  r["bytes_on_disk_before"] = before;
  r["bytes_on_disk"] = after;
  r["seconds"] = wallSeconds() - t0;
  r["threads"] = threads;
  r["peak_rss_bytes"] = peakRssBytes();
  // The build's report stays what it was but for where the forest is and its size;
  // each repack adds its own to "repacks".
  build["output"] = r["output"];
  build["bytes_on_disk"] = after;
  if (manifest.inputVertices)
    build["mb_per_million_input_vertices"] = double(after) / 1e6 / (double(manifest.inputVertices) / 1e6);
  if (!build.contains("repacks") || !build["repacks"].is_array()) build["repacks"] = nlohmann::json::array();
  build["repacks"].push_back(r);
  writeFileAtomically(work.path() / "build.json", build.dump(2) + "\n");
  if (opt.cancel && opt.cancel->load()) throw BuildCancelled{};
  work.publish(output);
  return r;
}

}  // namespace fv
