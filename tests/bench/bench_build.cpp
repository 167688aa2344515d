// bench_build [--triangles N] [--kinds assembly,isosurface] [--threads T] [--occlusion-comparison]
// Build throughput at the paper's parameters (leaf 8192, 16384 voxels, 262144 rays,
// theta-max 0.5): generates each model with fv-gen's library, builds it, and prints
// input triangles/s per core, where the time goes, bytes per million vertices and
// peak RSS. With --occlusion-comparison it also builds with --no-occlusion and
// prints the fraction of voxels environment occlusion removed (paper: 25%
// isosurface, 43% Boeing 777).

#include "../support/TestUtil.h"

#include <fv/core/CommandLine.h>
#include <fv/core/Error.h>
#include <fv/build/ForestBuilder.h>
#include <fv/gen/Generators.h>
#include <fv/gen/PlyWriter.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <sstream>

namespace {

// Ctrl-C, TERM or HUP: the build stops at its next check and the scratch
// directory (the generated models, gigabytes at 10^8 triangles) goes with it.
std::atomic<bool> gCancel{false};
extern "C" void onSignal(int) { gCancel = true; }

// The generators take minutes at 10^8 triangles and know nothing of signals: their
// output checks for one every 64K faces.
class CancellableMesh final : public fv::MeshBuilder {
 public:
  explicit CancellableMesh(fv::MeshBuilder& out) : mOut(out) {}
  std::uint64_t addVertex(const glm::dvec3& p, const glm::vec3& n, std::uint32_t rgba) override {
    return mOut.addVertex(p, n, rgba);
  }
  void addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) override {
    if ((++mFaces & 0xFFFF) == 0 && gCancel) throw fv::BuildCancelled{};
    mOut.addFace(a, b, c);
  }
  std::uint64_t vertexCount() const override { return mOut.vertexCount(); }
  std::uint64_t faceCount() const override { return mOut.faceCount(); }

 private:
  fv::MeshBuilder& mOut;
  std::uint64_t mFaces = 0;
};

int run(int argc, char** argv) {
  CLI::App app{"bench_build: forest construction throughput"};
  std::uint64_t triangles = 2000000;
  std::string kinds = "assembly,isosurface";
  int threads = 0;
  bool comparison = false;
  app.add_option("--triangles", triangles, "triangles per model")->check(CLI::Range(std::uint64_t(1), std::uint64_t(4000000000)));  // fv-gen's
  app.add_option("--kinds", kinds, "model classes, comma-separated (fv-gen's)");
  app.add_option("--threads", threads, "build threads; 0: all cores")->check(CLI::Range(0, 1024));
  app.add_flag("--occlusion-comparison", comparison, "also build without environment occlusion and compare");
  if (const auto status = fv::cli::parse(app, argc, argv, "bench_build")) return *status;
  for (const int s : {SIGINT, SIGTERM, SIGHUP})
    if (std::signal(s, SIG_IGN) != SIG_IGN) std::signal(s, onSignal);
  // Every class checked before the table starts, so a misspelt one is the only output.
  std::vector<std::string> kindList;
  std::stringstream ks(kinds);
  for (std::string kind; std::getline(ks, kind, ',');) {
    const auto& known = fv::generatorKinds();
    if (std::find(known.begin(), known.end(), kind) == known.end())
      throw fv::Error("--kinds: unknown model class '" + kind + "' (isosurface, assembly or scan)");
    kindList.push_back(kind);
  }
  if (kindList.empty()) throw fv::Error("--kinds: no model class given");
  fv::test::ScratchDir dir("fvbench");
  std::printf("%-11s %9s %8s %12s %7s %8s %6s %9s %8s %7s %8s %9s\n", "model", "triangles", "seconds", "tris/s/core",
              "MB/Mv", "peak MB", "bsp%", "sampling%", "fitting%", "leaves%", "writing%", "occl.rm%");
  for (const std::string& kind : kindList) {
    const auto ply = dir / (kind + ".ply");
    {
      fv::PlyWriter w(ply, {});
      fv::GenOptions g;
      g.triangles = triangles;
      CancellableMesh mesh(w);
      fv::generate(kind, g, mesh);
      w.finish();
    }
    if (gCancel) throw fv::BuildCancelled{};
    fv::ForestBuildOptions o;
    o.threads = threads;
    o.cancel = &gCancel;
    const nlohmann::json r = fv::buildForest({ply}, dir / (kind + ".fvf"), o);
    double removed = -1;
    if (comparison) {
      fv::ForestBuildOptions n = o;
      n.params.occlusion = false;
      const nlohmann::json rn = fv::buildForest({ply}, dir / (kind + "-noocc.fvf"), n);
      const double with = r["voxels"]["total"].get<double>(), without = rn["voxels"]["total"].get<double>();
      removed = without > 0 ? 100.0 * (1.0 - with / without) : 0.0;
    }
    double total = 0;
    for (const char* p : {"bsp", "sampling", "fitting", "leaves", "writing"}) total += r["node_seconds"][p].get<double>();
    auto share = [&](const char* p) { return total > 0 ? 100.0 * r["node_seconds"][p].get<double>() / total : 0.0; };
    std::printf("%-11s %9llu %8.1f %12.0f %7.1f %8.0f %6.1f %9.1f %8.1f %7.1f %8.1f %9s\n", kind.c_str(),
                static_cast<unsigned long long>(triangles), r["seconds"]["total"].get<double>(),
                r["input_triangles_per_second_per_core"].get<double>(), r["mb_per_million_input_vertices"].get<double>(),
                r["peak_rss_bytes"].get<double>() / 1e6, share("bsp"), share("sampling"), share("fitting"),
                share("leaves"), share("writing"), removed < 0 ? "-" : std::to_string(int(removed + 0.5)).c_str());
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return fv::cli::guarded("bench_build", [&] {
    try {
      return run(argc, argv);
    } catch (const fv::BuildCancelled&) {
      std::fprintf(stderr, "bench_build: interrupted; its scratch directory is removed\n");
      return 130;
    }
  });
}
