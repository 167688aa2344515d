#pragma once
// Headless bench mode: renders a camera path at a fixed frame rate (path time, not
// wall time) and writes DIR/stats.csv (one row per frame), DIR/summary.json and,
// on request, DIR/frame-00000.png (or .exr) for every frame.

#include "FrameDriver.h"

#include <fv/scene/CameraPath.h>

#include <nlohmann/json_fwd.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace fv {

struct HeadlessOptions {
  std::filesystem::path out;
  int width = 1024, height = 768;
  double fps = 30.0;
  std::string frames;   // "", "png" or "exr"
  int frameEvery = 1;   // write every this many frames only
  int maxFrames = -1;   // stop early (for quick checks)
  int warmup = 0;       // render the first view this often before recording (warm caches)
  bool settle = false;  // render the first view until its cut is complete before recording
  bool quiet = false;
  // Ctrl-C (SIGINT, SIGTERM) ends the path at the next frame, with its stats written
  // (farvoxels --headless); off, the signals do what they did (a bench of many paths
  // must stop at once, not go on to the next).
  bool stopOnSignal = false;
  std::string gl;  // the GL the frames were drawn with, for summary.json (GlContext::glDescription)
};

struct HeadlessSummary {
  std::uint64_t frames = 0;
  double meanMs = 0, medianMs = 0, p99Ms = 0, maxMs = 0;
  double primitivesPerSecond = 0;   // all primitives drawn / all frame time
  double meanPrimitives = 0;
  double meanAvgProjPx = 0, maxProjPx = 0;
  // Frames whose average projected voxel is over the tolerance they were refined at
  // (their cut still waits for children: a cold start, or the I/O falling behind).
  std::uint64_t framesOverTolerance = 0;
  double meanTolerancePx = 0, maxTolerancePx = 0;  // as refined (they move under a frame budget)
  std::uint64_t peakRssBytes = 0, maxRamBytes = 0, maxGpuBytes = 0;
  // The largest resident set beyond the caches in any frame: RSS - RAM cache - the
  // GPU cache's allocated pages (on llvmpipe GPU buffers are this process's memory).
  std::int64_t maxRssOverCachesBytes = 0;
  // Ctrl-C (SIGINT, SIGTERM) ended the path early: `frames` were rendered, and
  // stats.csv and summary.json hold them.
  bool interrupted = false;
};

// The summary's figures as summary.json writes them.
nlohmann::json summaryJson(const HeadlessSummary& s);

HeadlessSummary runCameraPath(FrameDriver& driver, RenderTarget& target, const CameraPath& path,
                              const HeadlessOptions& options);

}  // namespace fv
