#include <fv/build/ForestBuilder.h>

#include <fv/build/Chunker.h>
#include <fv/build/ForestOutput.h>
#include <fv/core/AtomicFile.h>
#include <fv/core/Error.h>
#include <fv/core/ProcessStats.h>
#include <fv/format/Checksum.h>
#include <fv/render/View.h>
#include <fv/stage/InputFormat.h>
#include <fv/stage/Stager.h>

#include <fcntl.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <thread>

namespace fs = std::filesystem;

namespace fv {
namespace {

SourceFile hashSource(const fs::path& p) {
  SourceFile s;
  s.path = fs::absolute(p).string();
  const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw errorInFile(p.string(), "cannot open: " + lastSystemError());
  std::vector<char> buf(4u << 20);
  std::uint32_t crc = 0;
  for (;;) {
    const ssize_t n = ::read(fd, buf.data(), buf.size());
    if (n < 0) {
      ::close(fd);
      throw errorInFile(p.string(), "read failed: " + lastSystemError());
    }
    if (n == 0) break;
    crc = crc32c(buf.data(), static_cast<std::size_t>(n), crc);
    s.bytes += static_cast<std::uint64_t>(n);
  }
  ::close(fd);
  s.crc32c = crc;
  return s;
}

nlohmann::json vec(const glm::dvec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }

}  // namespace

nlohmann::json buildForest(const std::vector<fs::path>& inputs, const fs::path& outputArg, const ForestBuildOptions& opt) {
  const double t0 = wallSeconds();
  const fs::path output = resolveForestOutput(outputArg);
  if (inputs.empty()) throw Error("no input files");
  for (const auto& in : inputs) {
    std::error_code ec;
    if (!fs::is_regular_file(in, ec))
      throw errorInFile(in.string(), fs::exists(in, ec) ? "not a regular file" : "no such file");
    detectInputFormat(in);
  }
  checkForestOutput(output);
  // The report's temporary is made now, so a report that cannot be written fails
  // the build before it starts, and never after the forest has replaced the old one.
  std::unique_ptr<AtomicFile> reportFile;
  if (!opt.report.empty()) {
    std::error_code ec;
    const fs::path report = fs::weakly_canonical(opt.report, ec), out = fs::weakly_canonical(output, ec);
    if (fs::is_directory(opt.report, ec)) throw errorInFile(opt.report.string(), "is a directory, not a report file");
    for (const auto& in : inputs)
      if (fs::equivalent(in, opt.report, ec)) throw errorInFile(opt.report.string(), "is an input of this build, not a report file");
    // Inside the forest being replaced it would go with the old directory; inside any
    // other it would overwrite that forest's files.
    if (report == out || report.parent_path() == out || fs::exists(report.parent_path() / kManifestName, ec))
      throw errorInFile(opt.report.string(), "is inside a forest; write the report elsewhere (the forest has its own build.json)");
    reportFile = std::make_unique<AtomicFile>(opt.report, std::size_t(1) << 16);
  }
  const int threads = opt.threads > 0 ? opt.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  removeStaleWorkDirs(output);
  ForestWorkDir work(output);
  Progress progress(opt.progress);

  // Staging.
  progress.phase("staging", inputs.size());
  const fs::path soupPath = work.path() / "soup.fvs";
  ForestManifest manifest;
  manifest.params = opt.params;
  manifest.choices = {true, opt.strips, opt.leafLevels, opt.stl.facetNormals};
  StageCounts counts;
  nlohmann::json stageSummary;
  std::uint64_t inputVertices = 0;
  {
    SoupWriter writer(soupPath);
    Stager stager(writer);
    PlyReadOptions ply;
    ply.tempDir = work.path();
    for (const auto& in : inputs) {
      stageInput(in, stager, ply, opt.stl);
      manifest.sources.push_back(hashSource(in));
      progress.advance();
    }
    stager.finish();
    counts = stager.totals();
    inputVertices = stager.vertexCount();
    stageSummary = stager.summaryJson();
    // An empty forest is empty at the origin, not where the dropped triangles lay (a
    // model 1e308 away, all dropped, gave bounds no view could frame).
    manifest.boundsMin = counts.kept ? stager.boundsMin() : glm::dvec3(0.0);
    manifest.boundsMax = counts.kept ? stager.boundsMax() : glm::dvec3(0.0);
  }
  progress.done();
  if (opt.warn)
    for (const auto& w : stageSummary["warnings"]) opt.warn(w.get<std::string>());
  const double tStaged = wallSeconds();
  if (opt.cancel && opt.cancel->load()) throw BuildCancelled{};
  // Nothing kept (an input all NaNs, say): a forest already at the output stays, an
  // empty one in its place would only lose it. A new output is an empty forest.
  if (counts.kept == 0 && counts.read > 0 && isForestDirectory(output)) {
    std::string why;
    for (const auto& [reason, n] : stageSummary["dropped"].items())
      if (n.get<std::uint64_t>()) why += (why.empty() ? "" : ", ") + reason + " " + std::to_string(n.get<std::uint64_t>());
    throw errorInFile(output.string(), "left as it was: no triangle of the " + std::to_string(counts.read) +
                                           " read was kept (dropped: " + why + ")");
  }
  if (counts.kept > 0) {
    const double far = std::max(maxAbs(manifest.boundsMin), maxAbs(manifest.boundsMax));
    const double size = maxAbs(manifest.boundsMax - manifest.boundsMin);
    if (!(far <= kMostTimesItsSize * size)) {
      char why[200];
      std::snprintf(why, sizeof why,
                    "not built: the model lies %s its own size from the origin, where double precision cannot "
                    "hold its detail (at most %.0g times)",
                    timesItsSize(size > 0.0 ? far / size : INFINITY).c_str(), kMostTimesItsSize);
      throw errorInFile(output.string(), why);
    }
  }

  // Chunks and trees.
  const std::vector<ChunkFile> chunks = splitIntoChunks(soupPath, opt.params.chunkTris, work.path());
  if (chunks.size() > 65536)  // a tree has 16 bits in the runtime's cache keys (nodeKey)
    throw Error(std::to_string(chunks.size()) + " trees, more than a forest may hold (65536): give a larger --chunk-tris");
  const double tChunked = wallSeconds();
  TreeStats stats;
  std::uint64_t duplicates = 0, kept = 0;
  TreeBuildOptions to;
  to.params = opt.params;
  to.measureOcclusion = opt.measureOcclusion;
  to.strips = opt.strips;
  to.compression = opt.compression;
  to.leafLevels = opt.leafLevels;
  to.cancel = opt.cancel;
  for (const ChunkFile& chunk : chunks) {
    std::vector<StagedTriangle> tris;
    glm::dvec3 origin;
    duplicates += loadChunk(chunk, tris, &origin);
    if (chunk.path != soupPath) fs::remove(chunk.path);
    kept += tris.size();
    if (tris.empty()) continue;
    TreeInfo info;
    buildTree(tris, origin, static_cast<std::uint32_t>(manifest.trees.size()), work.path(), to, progress, info, stats);
    manifest.trees.push_back(info);
  }
  fs::remove(soupPath);
  manifest.inputTriangles = kept;
  manifest.inputVertices = inputVertices;

  const double tBuilt = wallSeconds();
  writeFileAtomically(work.pendingManifest(), manifestToJson(manifest));

  // The report.
  std::uint64_t bytes = 0;
  for (const auto& t : manifest.trees) bytes += t.idxBytes + t.datBytes;
  const double wall = wallSeconds() - t0;
  nlohmann::json r;
  r["output"] = fs::absolute(output).string();
  r["inputs"] = stageSummary["inputs"];
  r["warnings"] = stageSummary["warnings"];
  r["triangles_read"] = counts.read;
  r["triangles_kept"] = kept;
  nlohmann::json dropped = stageSummary["dropped"];
  dropped["duplicate"] = duplicates;
  r["dropped"] = dropped;
  r["input_vertices"] = inputVertices;
  r["parameters"] = {{"leaf_tris", opt.params.leafTris}, {"voxels", opt.params.voxels}, {"rays", opt.params.rays},
                     {"theta_max_deg", opt.params.thetaMaxDeg}, {"chunk_tris", opt.params.chunkTris},
                     {"seed", opt.params.seed}, {"occlusion", opt.params.occlusion}, {"threads", threads},
                     {"strips", opt.strips}, {"leaf_levels", opt.leafLevels}, {"stl_facet_normals", opt.stl.facetNormals},
                     {"compression", opt.compression}};
  r["trees"] = manifest.trees.size();
  r["nodes"] = stats.nodes;
  r["leaves"] = stats.leaves;
  r["inner_nodes"] = stats.nodes - stats.leaves;
  r["levels"] = stats.levels;
  r["leaf_triangles"] = stats.leafTriangles;
  r["voxels"] = {{"k1a", stats.voxels[0]}, {"k1b", stats.voxels[1]}, {"k2", stats.voxels[2]},
                 {"total", stats.voxels[0] + stats.voxels[1] + stats.voxels[2]}};
  if (opt.measureOcclusion && opt.params.occlusion) {
    const std::uint64_t total = stats.voxels[0] + stats.voxels[1] + stats.voxels[2];
    r["voxels_removed_by_occlusion"] = stats.voxelsRemoved;
    r["voxels_removed_fraction"] = total + stats.voxelsRemoved ? double(stats.voxelsRemoved) / double(total + stats.voxelsRemoved) : 0.0;
  }
  r["rays"] = stats.rays;
  r["samples"] = stats.samples;
  r["occluded_rays"] = stats.occluded;
  nlohmann::json phases = {{"staging", tStaged - t0}, {"chunking", tChunked - tStaged}, {"trees", tBuilt - tChunked}};
  nlohmann::json nodeSeconds;
  for (int p = 0; p < 5; ++p) nodeSeconds[kTreePhases[p]] = stats.seconds[p];
  r["seconds"] = phases;
  r["seconds"]["total"] = wall;
  // Time attributed to each phase inside the tree builds (summed over nodes, so
  // concurrent work counts in full): where the time goes.
  r["node_seconds"] = nodeSeconds;
  r["input_triangles_per_second_per_core"] = wall > 0 ? double(counts.read) / wall / threads : 0.0;
  r["peak_rss_bytes"] = peakRssBytes();
  r["bytes_on_disk"] = bytes;
  r["mb_per_million_input_vertices"] = inputVertices ? double(bytes) / 1e6 / (double(inputVertices) / 1e6) : 0.0;
  r["bounds"] = {{"min", vec(manifest.boundsMin)}, {"max", vec(manifest.boundsMax)}};
  const std::string report = r.dump(2) + "\n";
  writeFileAtomically(work.path() / "build.json", report);
  if (opt.cancel && opt.cancel->load()) throw BuildCancelled{};

  // forest.json appears last; then the directory goes into place.
  if (reportFile) reportFile->write(report.data(), report.size());
  work.publish(output);
  if (reportFile) reportFile->commit();
  return r;
}

}  // namespace fv
