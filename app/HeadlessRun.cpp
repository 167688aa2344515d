#include "HeadlessRun.h"

#include "ProgressLine.h"
#include "StopOnSignal.h"

#include <fv/core/AtomicFile.h>
#include <fv/core/Error.h>
#include <fv/core/ProcessStats.h>
#include <fv/format/ForestManifest.h>
#include <fv/image/Image.h>

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <optional>
#include <regex>

namespace fv {

namespace {

// The output directory, held for one run: a second run into it at the same time
// would interleave its frames with this one's (an advisory lock on the directory,
// gone with the process however it ends; runs on one host only). Where no lock can
// be had (a directory that cannot be listed, a file system without locks) the run
// goes on without it.
class OutputLock {
 public:
  explicit OutputLock(const std::filesystem::path& dir) {
    mFd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (mFd < 0) return;
    int r;
    while ((r = ::flock(mFd, LOCK_EX | LOCK_NB)) != 0 && errno == EINTR) {}
    if (r == 0) return;
    const bool held = errno == EWOULDBLOCK;
    ::close(mFd);
    mFd = -1;
    if (held) throw errorInFile(dir.string(), "another farvoxels run is writing here");
  }
  ~OutputLock() {
    if (mFd >= 0) ::close(mFd);
  }
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  int mFd = -1;
};

// What an earlier run wrote into the same directory (frame-NNNNN.png or .exr,
// stats.csv, summary.json): all of it goes before this run writes anything, or a
// shorter or failed run would leave the other's frames or figures beside its own.
void removeEarlierRun(const std::filesystem::path& dir) {
  static const std::regex kFrame(R"(frame-[0-9]{5,}\.(png|exr))");
  std::error_code ec;
  std::vector<std::pair<std::filesystem::path, bool>> old;  // and whether it is a figures file
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const bool figures = name == "stats.csv" || name == "summary.json";
    if (e.is_regular_file(ec) && (figures || std::regex_match(name, kFrame))) old.emplace_back(e.path(), figures);
  }
  // The figures must go (they would pass for this run's); a frame that cannot be
  // removed is overwritten if this run writes one of its name, and fails then.
  for (const auto& [p, figures] : old)
    if (!std::filesystem::remove(p, ec) && ec && figures) throw errorInFile(p.string(), "cannot remove: " + ec.message());
}

}  // namespace

HeadlessSummary runCameraPath(FrameDriver& driver, RenderTarget& target, const CameraPath& path,
                              const HeadlessOptions& o) {
  std::error_code ec;
  // A forest is rebuilt by replacing its directory: what was written into it would go.
  refuseInsideForest(o.out, true);
  std::filesystem::create_directories(o.out, ec);
  if (ec) throw errorInFile(o.out.string(), "cannot create: " + ec.message());
  const OutputLock lock(o.out);
  removeEarlierRun(o.out);
  std::optional<StopOnSignal> stop;
  if (o.stopOnSignal) stop.emplace();
  else stopSignalled() = false;
  // In doubles first: a path of 1e18 s (or an infinite one) overflows the count.
  const double count = std::min(std::floor(path.duration() * o.fps + 1e-9) + 1.0, 9e18);
  const std::uint64_t frames = static_cast<std::uint64_t>(o.maxFrames >= 0 ? std::min(count, double(o.maxFrames)) : count);
  const View first = path.at(path.keys.front().t, o.width, o.height);
  for (int w = 0; w < o.warmup && !stopSignalled(); ++w) driver.frame(first, target);
  if (o.settle && !stopSignalled()) driver.settle(first, target, 400, &stopSignalled());
  // The path starts once the first view draws something: every tree's root is asked
  // for at the first frame, and until one arrives a frame has nothing to draw (a cold
  // run's first 4-14 frames were empty, 0.2 ms each, and pulled a short run's median
  // down). Not if nothing is coming (an empty model), nor past 5 s.
  for (const double t0 = wallSeconds(); !stopSignalled() && wallSeconds() - t0 < 5.0;) {
    const FrameStats f = driver.frame(first, target);
    if (f.refine.drawn > 0 || !f.streaming()) break;
  }

  std::string csv = statsCsvHeader() + "\n";
  std::vector<double> ms;
  HeadlessSummary s;
  double prims = 0, seconds = 0, projSum = 0, tolSum = 0;
  std::uint64_t voxelFrames = 0;  // frames that drew voxels: a leaf-only frame has no voxel size
  std::uint64_t done = 0;
  // Redrawn in place on a terminal, a plain line every 5 s into a log; a line left
  // open is ended before anything else is said (an error came after it on one line).
  const bool terminal = progressRedraws();
  struct EndsTheLine {
    ~EndsTheLine() { endProgressLine(); }
  } atExit;
  double lastLine = 0.0;
  for (std::uint64_t i = 0; i < frames && !stopSignalled(); ++i, ++done) {
    const double t = path.keys.front().t + double(i) / o.fps;
    FrameStats f = driver.frame(path.at(t, o.width, o.height), target);
    f.frame = i;
    csv += statsCsvRow(f) + "\n";
    ms.push_back(f.ms);
    prims += double(f.primitives());
    seconds += f.ms / 1000.0;
    if (f.refine.voxels() > 0) {
      projSum += f.refine.averageVoxelPx();
      ++voxelFrames;
    }
    tolSum += f.tolerancePx;
    // At full resolution (tolerance 0) any voxel is over it: the leaves were not all in.
    if (f.tolerancePx > 0.0 ? f.refine.averageVoxelPx() > f.tolerancePx : f.refine.voxels() > 0) ++s.framesOverTolerance;
    s.maxTolerancePx = std::max(s.maxTolerancePx, f.tolerancePx);
    s.maxProjPx = std::max(s.maxProjPx, f.refine.maxVoxelPx);
    s.maxRamBytes = std::max(s.maxRamBytes, f.ramBytes);
    s.maxGpuBytes = std::max(s.maxGpuBytes, f.gpuBytes);
    s.maxRssOverCachesBytes = std::max(s.maxRssOverCachesBytes, std::int64_t(f.rssBytes) - std::int64_t(f.ramBytes) - std::int64_t(f.gpuAllocatedBytes));
    if (!o.frames.empty() && i % std::uint64_t(std::max(1, o.frameEvery)) == 0) {
      char name[64];
      std::snprintf(name, sizeof name, "frame-%05llu.%s", static_cast<unsigned long long>(i), o.frames.c_str());
      const Image img = target.readColor();
      if (o.frames == "exr") writeExr(o.out / name, img);
      else writePng(o.out / name, img);
    }
    const bool last = i + 1 == frames;
    if (!o.quiet && (terminal ? i % 30 == 0 || last : wallSeconds() - lastLine >= 5.0 || last)) {
      char text[128];
      std::snprintf(text, sizeof text, "farvoxels: frame %llu/%llu  %.1f ms  %llu primitives   ",
                    static_cast<unsigned long long>(i + 1), static_cast<unsigned long long>(frames), f.ms,
                    static_cast<unsigned long long>(f.primitives()));
      showProgressLine(text);
      lastLine = wallSeconds();
    }
  }
  endProgressLine();
  writeFileAtomically(o.out / "stats.csv", csv);

  s.frames = done;
  s.interrupted = stopSignalled() || done < frames;
  if (!ms.empty()) {
    std::vector<double> sorted = ms;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t n = sorted.size();  // an even count's median: the mean of its middle two
    s.medianMs = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
    s.p99Ms = sorted[std::min(sorted.size() - 1, static_cast<std::size_t>(std::ceil(0.99 * double(sorted.size()))) - 1)];
    s.maxMs = sorted.back();
    s.meanMs = seconds * 1000.0 / double(ms.size());
    s.meanPrimitives = prims / double(ms.size());
    s.meanAvgProjPx = voxelFrames ? projSum / double(voxelFrames) : 0.0;
    s.meanTolerancePx = tolSum / double(ms.size());
  }
  s.primitivesPerSecond = seconds > 0 ? prims / seconds : 0.0;
  s.peakRssBytes = peakRssBytes();
  nlohmann::json j = summaryJson(s);
  j["width"] = o.width;
  j["height"] = o.height;
  j["tolerance_px"] = driver.options().tolerancePx;
  j["frame_budget_ms"] = driver.options().frameBudgetMs;
  j["max_tolerance_px"] = driver.options().maxTolerancePx;
  j["splats"] = driver.options().renderer.splats == SplatPath::Compute ? "compute" : "points";
  j["cull_backfaces"] = driver.options().renderer.cullBackFaces;
  if (!o.gl.empty()) j["gl"] = o.gl;
  if (s.interrupted) j["interrupted"] = true;
  writeFileAtomically(o.out / "summary.json", j.dump(2) + "\n");
  return s;
}

nlohmann::json summaryJson(const HeadlessSummary& s) {
  return {{"frames", s.frames},
          {"mean_ms", s.meanMs},
          {"median_ms", s.medianMs},
          {"p99_ms", s.p99Ms},
          {"max_ms", s.maxMs},
          {"p99_over_median", s.medianMs > 0 ? s.p99Ms / s.medianMs : 0.0},
          {"primitives_per_second", s.primitivesPerSecond},
          {"mean_primitives", s.meanPrimitives},
          {"mean_avg_proj_px", s.meanAvgProjPx},
          {"max_proj_px", s.maxProjPx},
          {"frames_over_tolerance", s.framesOverTolerance},
          {"mean_tolerance_px", s.meanTolerancePx},
          {"max_governed_tolerance_px", s.maxTolerancePx},
          {"peak_rss_bytes", s.peakRssBytes},
          {"max_ram_cache_bytes", s.maxRamBytes},
          {"max_gpu_cache_bytes", s.maxGpuBytes},
          {"max_rss_over_caches_bytes", s.maxRssOverCachesBytes}};
}

}  // namespace fv
