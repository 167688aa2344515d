// fv-gen KIND --triangles N --seed S -o OUT.ply|.obj|.stl|.glb [--offset X Y Z]
//        [--degenerate F] [--nonfinite F] [--threads T]
// Writes a deterministic synthetic hard case as binary PLY with normals and colours,
// or as OBJ, binary STL or binary glTF (the readers' benchmarks and tests).

#include <fv/core/AtomicFile.h>
#include <fv/core/CommandLine.h>
#include <fv/core/Error.h>
#include <fv/core/ProcessStats.h>
#include <fv/format/ForestManifest.h>
#include <fv/gen/Generators.h>
#include <fv/gen/HardCaseInjector.h>
#include <fv/gen/MeshFileWriter.h>

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

int main(int argc, char** argv) {
  CLI::App app{"fv-gen: deterministic synthetic hard cases for farvoxels, as binary PLY (or OBJ, binary STL or GLB)"};
  std::string kind, output;
  std::uint64_t triangles = 1000000, seed = 1;
  std::vector<double> offset;
  double degenerate = 0.0, nonfinite = 0.0;
  int threads = 0;
  bool quiet = false;
  app.add_option("kind", kind, "isosurface | assembly | scan")->required()->check(CLI::IsMember(fv::generatorKinds()));
  app.add_option("-n,--triangles", triangles, "number of triangles in the file (within 1%)")->check(CLI::Range(1ull, 4000000000ull));
  app.add_option("-s,--seed", seed, "random seed; the same seed gives the same bytes")->check(fv::cli::unsigned64());
  app.add_option("-o,--output", output, "output path: .ply, .obj, .stl or .glb")->required();
  app.add_option("--offset", offset, "translate the model by X Y Z (written in double precision)")->expected(3);
  app.add_option("--degenerate", degenerate, "fraction of zero-area, collinear and duplicate triangles")->check(CLI::Range(0.0, 0.9));
  app.add_option("--nonfinite", nonfinite, "fraction of triangles with NaN or infinite vertices")->check(CLI::Range(0.0, 0.9));
  app.add_option("-j,--threads", threads, "worker threads (0: all cores)")->check(fv::cli::range(0, 1024));
  app.add_flag("-q,--quiet", quiet, "print nothing on success");
  if (const auto status = fv::cli::parse(app, argc, argv, "fv-gen")) return *status;
  try {
    if (degenerate + nonfinite > 0.9) throw fv::Error("--degenerate plus --nonfinite must stay below 0.9");
    fv::checkOutputFile(output);  // before generating, not after
    fv::refuseInsideForest(output);
    const double t0 = fv::wallSeconds();
    fv::MeshFileOptions wo;
    if (!offset.empty()) {
      wo.offset = {offset[0], offset[1], offset[2]};
      wo.doublePositions = offset[0] != 0.0 || offset[1] != 0.0 || offset[2] != 0.0;
    }
    wo.comment = "fv-gen " + kind + " --triangles " + std::to_string(triangles) + " --seed " + std::to_string(seed);
    const std::unique_ptr<fv::MeshFileWriter> out = fv::makeMeshFileWriter(output, wo);
    fv::MeshFileWriter& writer = *out;
    fv::HardCaseInjector injector(writer, triangles, degenerate, nonfinite, seed);
    fv::GenOptions go;
    go.triangles = injector.goodFaces();
    go.seed = seed;
    go.threads = threads;
    fv::generate(kind, go, injector);
    injector.finish();
    writer.finish();
    if (!quiet) {
      const auto& inj = injector.injected();
      std::printf("%s: %llu triangles, %llu vertices (%s) in %.1f s; injected %llu repeated-vertex, %llu collinear, "
                  "%llu duplicate, %llu non-finite\n",
                  output.c_str(), static_cast<unsigned long long>(writer.faceCount()),
                  static_cast<unsigned long long>(writer.vertexCount()), kind.c_str(), fv::wallSeconds() - t0,
                  static_cast<unsigned long long>(inj.repeatedVertex), static_cast<unsigned long long>(inj.collinear),
                  static_cast<unsigned long long>(inj.duplicate), static_cast<unsigned long long>(inj.nonfinite));
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fv-gen: error: %s\n", e.what());
    return 1;
  }
}
