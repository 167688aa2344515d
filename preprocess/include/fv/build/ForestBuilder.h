#pragma once
// fv-build's whole pipeline: stage the inputs, split into chunks, build one tree per
// chunk, write forest.json and build.json, and only then move the forest into place.
// Everything happens in NAME.fvf.work-PID beside the output; an existing forest at
// NAME.fvf is swapped out atomically (renameat2 RENAME_EXCHANGE) and removed after.
// An interrupted build leaves no forest.json anywhere, so nothing partial loads.

#include <fv/build/Progress.h>
#include <fv/build/TreeBuilder.h>
#include <fv/format/ForestManifest.h>
#include <fv/stage/StlReader.h>

#include <nlohmann/json_fwd.hpp>

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace fv {

struct ForestBuildOptions {
  BuildParams params;
  int threads = 0;                        // 0: all cores
  bool measureOcclusion = false;          // count the voxels environment occlusion removes (re-traces occluded rays)
  bool strips = true;
  bool leafLevels = true;                 // coarser levels of each leaf (LeafSimplifier.h)
  int compression = 9;                    // zstd level of the payloads, 1-19 (PayloadCompression.h); 0: raw
  StlReadOptions stl;                     // STL: facet normals or welded (StlReader.h)
  std::filesystem::path report;           // also write build.json here (besides NAME.fvf/build.json)
  Progress::Mode progress = Progress::Mode::Off;
  const std::atomic<bool>* cancel = nullptr;
  // Told each reader's warning (a texture that cannot be read) once staging is done,
  // before the build goes on; build.json keeps them too ("warnings").
  std::function<void(const std::string&)> warn;
};

// Builds the forest; returns the build report (also written as NAME.fvf/build.json).
// Throws fv::Error on bad input, BuildCancelled when cancelled; nothing is left
// behind in either case.
nlohmann::json buildForest(const std::vector<std::filesystem::path>& inputs, const std::filesystem::path& output,
                           const ForestBuildOptions& options);

}  // namespace fv
