#pragma once
// One chunk to one tree: the Embree scene and the SAH BSP of the chunk, then every
// node's payload — leaves (LeafBuilder) and inner nodes (InnerNodeBuilder) — computed
// in parallel in batches and appended in record order, so RAM holds one batch of
// payloads and the output does not depend on the number of threads.

#include <fv/build/InnerNodeBuilder.h>
#include <fv/build/Progress.h>
#include <fv/format/ForestManifest.h>
#include <fv/stage/StagedSoup.h>

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace fv {

struct TreeBuildOptions {
  BuildParams params;
  bool measureOcclusion = false;
  bool strips = true;
  bool leafLevels = true;
  int compression = 9;  // zstd level of the payloads (PayloadCompression.h); 0: stored raw
  const std::atomic<bool>* cancel = nullptr;  // checked between batches
};

struct TreeStats {
  std::uint32_t nodes = 0, leaves = 0, levels = 0;
  std::uint64_t leafTriangles = 0, voxels[3] = {0, 0, 0}, voxelsRemoved = 0;
  std::uint64_t rays = 0, samples = 0, occluded = 0;
  double seconds[5] = {0, 0, 0, 0, 0};  // bsp (incl. Embree), sampling, fitting, leaves, writing (CPU seconds)
  void add(const TreeStats& o);
};

// Phases of TreeStats::seconds, for reports.
inline constexpr const char* kTreePhases[5] = {"bsp", "sampling", "fitting", "leaves", "writing"};

// `triangles` are relative to `soupOrigin`. Writes tree-K.idx/.dat into `dir`.
void buildTree(const std::vector<StagedTriangle>& triangles, const glm::dvec3& soupOrigin, std::uint32_t tree,
               const std::filesystem::path& dir, const TreeBuildOptions& options, Progress& progress, TreeInfo& info,
               TreeStats& stats);

// Thrown when TreeBuildOptions::cancel is set.
struct BuildCancelled {};

}  // namespace fv
