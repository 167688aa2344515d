// fv-build INPUT... -o NAME.fvf [options]       build a Far Voxels forest
// fv-build INPUT... -o DIR --stage-only         only stage, print a JSON summary
// fv-build OLD.fvf -o NAME.fvf --repack         store a forest's payloads again

#include <fv/build/ForestBuilder.h>
#include <fv/build/ForestRepacker.h>
#include <fv/core/CommandLine.h>
#include <fv/core/Error.h>
#include <fv/format/ForestManifest.h>
#include <fv/core/ProcessStats.h>
#include <fv/core/ReadFile.h>
#include <fv/stage/InputFormat.h>
#include <fv/stage/Stager.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>

namespace fs = std::filesystem;

namespace {

std::atomic<bool> gCancel{false};

extern "C" void onSignal(int) {
  gCancel = true;
  // A second Ctrl-C ends the process at once; the next build sweeps up.
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  std::signal(SIGHUP, SIG_DFL);
}

// --stage-only has nothing to poll a cancel flag: a signal ends it at once. The soup
// being written has no name yet (AtomicFile.h), so a staging directory the run made
// is empty then and goes too (rmdir is async-signal-safe; a directory that is not
// empty stays).
char gStageDir[4096];

extern "C" void onStageSignal(int sig) {
  if (gStageDir[0] != '\0') ::rmdir(gStageDir);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

void printWarning(const std::string& w) { std::fprintf(stderr, "fv-build: warning: %s\n", w.c_str()); }

// Removes an output directory this run created, if the run fails.
class CreatedDirGuard {
 public:
  explicit CreatedDirGuard(const fs::path& dir) : mDir(dir) {
    std::error_code ec;
    if (!fs::exists(mDir, ec)) {
      fs::create_directories(mDir, ec);
      if (ec) throw fv::errorInFile(mDir.string(), "cannot create directory: " + ec.message());
      mCreated = true;
    } else if (!fs::is_directory(mDir, ec)) {
      throw fv::errorInFile(mDir.string(), "exists and is not a directory");
    }
  }
  ~CreatedDirGuard() {
    if (mCreated && !mKeep) {
      std::error_code ec;
      fs::remove_all(mDir, ec);
    }
  }
  void keep() { mKeep = true; }

 private:
  fs::path mDir;
  bool mCreated = false;
  bool mKeep = false;
};

int stageOnly(const std::vector<std::string>& inputs, const fs::path& outDir, const fv::StlReadOptions& stl) {
  const double t0 = fv::wallSeconds();
  for (const auto& in : inputs) {
    fv::regularFileSize(in);  // "no such file" or "not a regular file" (a FIFO would be waited on)
    fv::detectInputFormat(in);  // fail on an unknown format before creating anything
  }
  std::error_code ec;
  if (fs::exists(outDir / fv::kManifestName, ec))
    throw fv::errorInFile(outDir.string(), "is a forest; --stage-only writes a staging directory, give another");
  fv::refuseInsideForest(outDir, true);
  const bool existed = fs::exists(outDir, ec);
  CreatedDirGuard guard(outDir);
  if (!existed && outDir.native().size() < sizeof gStageDir) {
    std::memcpy(gStageDir, outDir.c_str(), outDir.native().size() + 1);
    for (const int sig : {SIGINT, SIGTERM})
      if (std::signal(sig, onStageSignal) == SIG_IGN) std::signal(sig, SIG_IGN);
    if (std::signal(SIGHUP, SIG_IGN) != SIG_IGN) std::signal(SIGHUP, onStageSignal);
  }
  const fs::path soup = outDir / "soup.fvs";
  fv::SoupWriter writer(soup);
  fv::Stager stager(writer);
  fv::PlyReadOptions ply;
  ply.tempDir = outDir;
  for (const auto& in : inputs) fv::stageInput(in, stager, ply, stl);
  stager.finish();
  nlohmann::json summary = stager.summaryJson();
  summary["soup"] = soup.string();
  summary["soup_bytes"] = fs::file_size(soup);
  summary["seconds"] = fv::wallSeconds() - t0;
  summary["peak_rss_bytes"] = fv::peakRssBytes();
  for (const std::string& w : stager.warnings()) printWarning(w);
  fv::writeFileAtomically(outDir / "stage.json", summary.dump(2) + "\n");
  guard.keep();
  std::cout << summary.dump(2) << std::endl;
  return 0;
}

// Ctrl-C, TERM or HUP (unless started under nohup) cancel a build or a repack.
void installCancelHandlers() {
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  if (std::signal(SIGHUP, SIG_IGN) != SIG_IGN) std::signal(SIGHUP, onSignal);
}

int repackOnly(const std::vector<std::string>& inputs, const fs::path& output, int compression, int threads, bool quiet) {
  if (inputs.size() != 1) throw fv::Error("--repack takes one forest, not " + std::to_string(inputs.size()) + " inputs");
  fv::ForestRepackOptions o;
  o.compression = compression;
  o.threads = threads;
  o.progress = quiet ? fv::Progress::Mode::Off : fv::Progress::detect();
  o.cancel = &gCancel;
  o.warn = printWarning;
  installCancelHandlers();
  const nlohmann::json r = fv::repackForest(inputs[0], output, o);
  if (!quiet)
    std::fprintf(stderr, "fv-build: %s: %llu nodes repacked, %.1f MB -> %.1f MB (%llu of %llu leaves mesh-coded) in %.1f s\n",
                 output.c_str(), r["nodes"].get<unsigned long long>(), r["bytes_on_disk_before"].get<double>() / 1e6,
                 r["bytes_on_disk"].get<double>() / 1e6, r["leaves_mesh_coded"].get<unsigned long long>(),
                 r["leaves"].get<unsigned long long>(), r["seconds"].get<double>());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"fv-build: stage triangle soups and build Far Voxels forests, or store a forest again (--repack)"};
  std::vector<std::string> inputs;
  std::string output, report;
  bool stage = false, noOcclusion = false, occlusionStats = false, noStrips = false, noLeafLevels = false, quiet = false,
       stlFacetNormals = false;
  fv::BuildParams p;
  int threads = 0;
  app.add_option("inputs", inputs, "input models (.ply .obj .stl .off .gltf .glb), or with --repack one forest (NAME.fvf)")->required();
  app.add_option("-o,--output", output, "output forest NAME.fvf (a directory with --stage-only)")->required();
  // Options of a build, which a repack (nothing built) refuses.
  std::vector<CLI::Option*> buildOnly;
  buildOnly.push_back(app.add_option("--leaf-tris", p.leafTris, "triangles per leaf, about (a node of more than 1.41x this is split; clipping adds some)")->check(CLI::Range(16u, 1u << 20))->capture_default_str());
  buildOnly.push_back(app.add_option("--voxels", p.voxels, "voxels per inner node (about)")->check(CLI::Range(8u, 1u << 22))->capture_default_str());
  buildOnly.push_back(app.add_option("--rays", p.rays, "sampling rays per inner node")->check(CLI::Range(256u, 1u << 28))->capture_default_str());
  buildOnly.push_back(app.add_option("--theta-max", p.thetaMaxDeg, "largest angle a voxel may subtend, degrees")->check(CLI::Range(0.001, 45.0))->capture_default_str());
  buildOnly.push_back(app.add_option("--chunk-tris", p.chunkTris, "triangles per tree (chunk) at most")->check(CLI::Range(1000ull, 4000000000ull))->capture_default_str());
  app.add_option("-j,--threads", threads, "worker threads (0: all cores); the output does not depend on it")->check(fv::cli::range(0, 1024));
  buildOnly.push_back(app.add_option("--seed", p.seed, "random seed of the sampling")->check(fv::cli::unsigned64())->capture_default_str());
  buildOnly.push_back(app.add_option("--report", report, "also write the build report (JSON) to this file"));
  buildOnly.push_back(app.add_flag("--no-occlusion", noOcclusion, "sample each node on its own, ignoring occluders outside it (the paper's comparison)"));
  buildOnly.push_back(app.add_flag("--occlusion-stats", occlusionStats, "also count the voxels environment occlusion removes (re-traces occluded rays from the node box: about +25% time)"));
  buildOnly.push_back(app.add_flag("--no-strips", noStrips, "store leaf triangles as lists even where strips are smaller"));
  int compression = 9;
  app.add_option("--compression", compression, "zstd level of the node payloads, 1 (fastest) to 19 (smallest); 0 stores them raw")->check(CLI::Range(0, 19))->capture_default_str();
  buildOnly.push_back(app.add_flag("--no-leaf-levels", noLeafLevels, "no coarser levels of the leaves (smaller files; the renderer then draws leaves as they are)"));
  buildOnly.push_back(app.add_flag("--stl-facet-normals", stlFacetNormals, "STL: light each facet by its own normal, flat, as the file has it (one pass, nothing held), instead of welding its corners by position for smooth normals with 60-degree creases (two passes, ~55 bytes per distinct position; near facet colours are made one there)"));
  app.add_flag("-q,--quiet", quiet, "no progress output");
  app.add_flag("--stage-only", stage, "only stage the inputs into OUT/soup.fvs and print a JSON summary");
  bool repack = false;
  CLI::Option* repackFlag = app.add_flag("--repack", repack, "the input is a forest: store its payloads again as --compression says (an older release's forest made as small as a new build's, nothing rebuilt; the output may be the input, replaced once the new one is complete)");
  for (CLI::Option* o : buildOnly) repackFlag->excludes(o);
  repackFlag->excludes("--stage-only");
  // Staging builds nothing and compresses nothing: an option it would ignore is refused.
  CLI::Option* stageFlag = app.get_option("--stage-only");
  for (CLI::Option* o : buildOnly)
    if (o->get_name() != "--stl-facet-normals") stageFlag->excludes(o);
  stageFlag->excludes("--compression");
  stageFlag->excludes("--threads");
  if (const auto status = fv::cli::parse(app, argc, argv, "fv-build")) return *status;
  try {
    if (stage) return stageOnly(inputs, output, fv::StlReadOptions{stlFacetNormals});
    if (repack) return repackOnly(inputs, output, compression, threads, quiet);
    if (p.chunkTris < p.leafTris) throw fv::Error("--chunk-tris must be at least --leaf-tris");
    p.occlusion = !noOcclusion;
    fv::ForestBuildOptions o;
    o.params = p;
    o.threads = threads;
    o.measureOcclusion = occlusionStats;
    o.strips = !noStrips;
    o.leafLevels = !noLeafLevels;
    o.compression = compression;
    o.stl.facetNormals = stlFacetNormals;
    o.report = report;
    o.progress = quiet ? fv::Progress::Mode::Off : fv::Progress::detect();
    o.cancel = &gCancel;
    o.warn = printWarning;
    installCancelHandlers();
    std::vector<fs::path> in(inputs.begin(), inputs.end());
    const nlohmann::json r = fv::buildForest(in, output, o);
    if (!quiet) {
      std::fprintf(stderr,
                   "fv-build: %s: %llu of %llu triangles kept -> %llu trees, %llu nodes, %llu voxels, %.1f MB (%.1f MB per M vertices) "
                   "in %.1f s (%.0f input triangles/s per core)\n",
                   output.c_str(), r["triangles_kept"].get<unsigned long long>(), r["triangles_read"].get<unsigned long long>(),
                   r["trees"].get<unsigned long long>(),
                   r["nodes"].get<unsigned long long>(), r["voxels"]["total"].get<unsigned long long>(),
                   r["bytes_on_disk"].get<double>() / 1e6, r["mb_per_million_input_vertices"].get<double>(),
                   r["seconds"]["total"].get<double>(), r["input_triangles_per_second_per_core"].get<double>());
    }
    // An input whose every triangle was dropped builds an empty forest; said even
    // with -q, since nothing else would tell (build.json has the reasons).
    if (r["triangles_kept"].get<unsigned long long>() == 0)
      std::fprintf(stderr, "fv-build: warning: %s: no triangle was kept of %llu read (see %s/build.json)\n", output.c_str(),
                   r["triangles_read"].get<unsigned long long>(), output.c_str());
    // Triangles are staged in float relative to their input's first vertex: one far
    // from the rest (a stray point) leaves the model's coordinates too coarse, and
    // its triangles are then dropped as collinear without anything else to say so.
    for (const auto& input : r["inputs"]) {
      const double read = input["triangles_read"].get<double>(), collinear = input["dropped"]["collinear"].get<double>();
      if (read > 0 && collinear >= 0.01 * read)
        std::fprintf(stderr,
                     "fv-build: warning: %s: %.0f of %.0f triangles (%.1f%%) dropped as collinear; coordinates are kept in "
                     "float relative to the first vertex, so a vertex far from the model (a stray first point?) costs them "
                     "their precision, unless the model is that full of slivers\n",
                     input["file"].get<std::string>().c_str(), collinear, read, 100.0 * collinear / read);
    }
    return 0;
  } catch (const fv::BuildCancelled&) {
    std::fprintf(stderr, "fv-build: cancelled; nothing was written\n");
    return 130;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fv-build: error: %s\n", e.what());
    return 1;
  }
}
