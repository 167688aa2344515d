// bench_render: the renderer's figures (paper §6, Table 2) in one run, so that every
// ratio compares numbers taken on the same machine minutes apart:
//   1. cold-cache fly-in (page cache dropped, empty RAM/GPU caches): p99 / median
//      frame time, and the resident set beyond the cache budgets; with
//      --frame-budget, the same fly-in again holding that frame time (the tolerance
//      it took is the price), and every 10th frame of both runs compared with the
//      same view settled at the fixed tolerance (what streaming and the budget cost
//      in image error);
//   2. overview orbit of FOREST at each orbit distance: primitives/s, frame time,
//      average and largest projected voxel size;
//   3. the same orbit on SMALL (the same class with 10x fewer triangles): the output
//      sensitivity ratio of frame times;
//   4. sampled views of the orbit rendered at the tolerance and at full resolution
//      (every leaf, less what occlusion and cluster culling find hidden), both
//      settled: the speed ratio and the image error between them; and the ratio to
//      every triangle drawn with no culling but the frustum's;
//   5. the fly-in warm, run again once caches as large as it needs hold it all,
//      which leaves only the path's own spread of work;
//   6. with --http-latency, the cold fly-in again with the forest served over HTTP
//      by a server in this process that waits that long before each response and
//      sends at most --http-mbps: what a network costs (paper §5: the data access
//      layer's remote side).
// Prints a table and writes --json. Not a test: nothing here asserts a time.
//
//   bench_render --forest iso10M.fvf --small iso1M.fvf --flyin assets/paths/isosurface-flyin.json

#include "FrameDriver.h"
#include "GlContext.h"
#include "HeadlessRun.h"
#include "RendererFlags.h"
#include "../support/HttpTestServer.h"

#include <fv/core/CommandLine.h>
#include <fv/core/AtomicFile.h>
#include <fv/core/Error.h>
#include <fv/core/MemoryPolicy.h>
#include <fv/core/ProcessStats.h>
#include <fv/format/ForestManifest.h>
#include <fv/image/Image.h>
#include <fv/image/ImageMetrics.h>
#include <fv/io/DataSource.h>
#include <fv/io/Forest.h>
#include <fv/scene/CameraPath.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

namespace {

namespace fs = std::filesystem;

// Evicts the forest's files from the OS page cache, so the next reads hit the disk.
void dropPageCache(const fs::path& forest) {
  for (const auto& e : fs::directory_iterator(forest)) {
    const int fd = ::open(e.path().c_str(), O_RDONLY);
    if (fd < 0) continue;
    ::fdatasync(fd);
    ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
    ::close(fd);
  }
}

struct Setup {
  fv::DriverOptions options;
  int width = 1024, height = 768;
  double fps = 3.0;
  fs::path out;
  std::string frames;  // "png": keep every 10th frame (for the error of the fly-ins)
};

std::unique_ptr<fv::FrameDriver> openDriver(const Setup& s, const std::string& forest, double tolerance,
                                            std::uint64_t gpuBudget = 0) {
  fv::DriverOptions o = s.options;
  o.tolerancePx = tolerance;
  if (gpuBudget) o.renderer.gpuBudgetBytes = gpuBudget;
  auto d = std::make_unique<fv::FrameDriver>(o, [](const std::string& m) { std::fprintf(stderr, "bench_render: %s\n", m.c_str()); });
  fv::addForest(d->scene(), d->library(), forest);
  fv::propagateTransforms(d->scene());
  return d;
}

// The fly-in path (bounds space allowed) in the driver's scene.
fv::CameraPath flyinOf(fv::FrameDriver& d, const std::string& file) {
  glm::dvec3 lo, hi;
  fv::sceneBounds(d.scene(), &lo, &hi);
  return fv::CameraPath::load(file, lo, hi);
}

fv::CameraPath orbitOf(fv::FrameDriver& d, double distance) {
  glm::dvec3 lo, hi;
  fv::sceneBounds(d.scene(), &lo, &hi);
  return fv::CameraPath::orbit(lo, hi, 10.0, 50.0, distance);
}

fv::HeadlessSummary runPath(const Setup& s, fv::FrameDriver& d, const fv::CameraPath& path, const std::string& name,
                            bool warm) {
  fv::RenderTarget target(s.width, s.height);
  fv::HeadlessOptions ho;
  ho.out = s.out / name;
  ho.width = s.width;
  ho.height = s.height;
  ho.fps = s.fps;
  ho.settle = warm;
  ho.quiet = true;
  ho.frames = s.frames;
  ho.frameEvery = 10;
  std::fprintf(stderr, "bench_render: %s ...\n", name.c_str());
  return fv::runCameraPath(d, target, path, ho);
}

// Settles a view, then times it: the median of three frames of the complete cut.
double settledMs(fv::FrameDriver& d, const fv::View& v, fv::RenderTarget& target, std::uint64_t* prims) {
  d.settle(v, target);
  std::vector<double> ms;
  for (int i = 0; i < 3; ++i) {
    const fv::FrameStats f = d.frame(v, target);
    ms.push_back(f.ms);
    *prims = f.primitives();
  }
  std::sort(ms.begin(), ms.end());
  return ms[1];
}

}  // namespace

int main(int argc, char** argv) {
  fv::retainFreedMemory();
  CLI::App app{"bench_render: frame time, primitive rate, output sensitivity and full-resolution ratio of the renderer"};
  std::string forest, small, flyin, jsonOut;
  fv::RendererFlags tuning;
  double frameBudget = 0.0, maxTolerance = fv::DriverOptions{}.maxTolerancePx;
  std::vector<double> distances{1.0, 2.5};
  Setup s;
  double tolerance = 1.0, ramMb = 256, gpuMb = 512, fullresGpuMb = 4096;
  int views = 3;
  app.add_option("--forest", forest, "the large forest (e.g. 10M triangles)")->required();
  app.add_option("--small", small, "the same class at a tenth of the triangles (output sensitivity)");
  CLI::Option* flyinOpt = app.add_option("--flyin", flyin, "fly-in camera path for the cold-cache run (JSON; bounds space allowed)");
  // Each of these runs the fly-in another way: without one they would do nothing.
  CLI::Option* budgetOpt = app.add_option("--frame-budget", frameBudget, "also fly in holding this frame time, ms (ToleranceGovernor)")
      ->check(CLI::Range(0.0, 1e6))
      ->needs(flyinOpt);
  app.add_option("--max-tolerance", maxTolerance, "the coarsest tolerance the frame budget may use, px")
      ->check(CLI::Range(0.01, 1000.0))
      ->needs(budgetOpt);
  app.add_option("--distances", distances, "orbit distances, in multiples of the framing distance")->delimiter(',')->check(fv::cli::range(0.001, 1e6));
  app.add_option("--tolerance", tolerance, "pixel tolerance")->check(CLI::Range(0.01, 100.0));
  app.add_option("--width", s.width, "frame width, pixels")->check(CLI::Range(16, 16384));
  app.add_option("--height", s.height, "frame height, pixels")->check(CLI::Range(16, 16384));
  app.add_option("--fps", s.fps, "frames per path-second of the orbit (the path lasts 10 s)")->check(fv::cli::range(0.1, 1000.0));
  app.add_option("--ram-cache", ramMb, "RAM cache budget, MB")->check(fv::cli::range(1.0, 1e7));
  app.add_option("--gpu-cache", gpuMb, "GPU cache budget, MB")->check(fv::cli::range(1.0, 1e7));
  app.add_option("--fullres-views", views, "orbit views compared with full resolution (0: skip)")->check(CLI::Range(0, 1000));
  tuning.add(app);
  double httpLatency = -1.0, httpMbps = 0.0;
  int httpWorkers = 0;
  CLI::Option* latencyOpt =
      app.add_option("--http-latency", httpLatency, "also fly in cold over HTTP from a server that waits this long before each response, ms")
          ->check(CLI::Range(0.0, 10000.0))
          ->needs(flyinOpt);
  app.add_option("--http-mbps", httpMbps, "that server's link rate, Mbit/s shared by all responses; 0: unlimited")
      ->check(CLI::Range(0.0, 1e6))
      ->needs(latencyOpt);
  app.add_option("--http-io-workers", httpWorkers, "I/O workers for the fly-in over HTTP (0: the viewer's default for remote forests)")
      ->check(CLI::Range(0, 64))
      ->needs(latencyOpt);
  app.add_option("--io-workers", s.options.ioWorkers, "threads that read, decode and check nodes")->check(CLI::Range(1, 64));
  bool renderThreadPages = false;
  app.add_flag("--render-thread-pages", renderThreadPages,
               "make GPU cache pages on the render thread when needed (stalling that frame), not ahead on a worker");
  app.add_option("--out", s.out, "directory for the stats.csv of each run")->default_val("bench-render-out");
  app.add_option("--json", jsonOut, "also write the figures to this JSON file");
  if (const auto status = fv::cli::parse(app, argc, argv, "bench_render")) return *status;

  try {
    s.options.ramBudgetBytes = static_cast<std::uint64_t>(ramMb * 1048576.0);
    s.options.renderer.gpuBudgetBytes = static_cast<std::uint64_t>(gpuMb * 1048576.0);
    tuning.apply(s.options);
    if (frameBudget > 0 && maxTolerance < tolerance) throw fv::Error("--max-tolerance must be at least --tolerance");
    if (!jsonOut.empty()) {  // before minutes of benchmark, not after
      fv::checkOutputFile(jsonOut);
      fv::refuseInsideForest(jsonOut);
    }
    // Not inside a forest (the runs would refuse it, after this made the directory).
    fv::refuseInsideForest(s.out, true);
    {
      std::error_code ec;
      fs::create_directories(s.out, ec);
      if (ec) throw fv::errorInFile(s.out, "cannot create: " + ec.message());
    }
    // Inputs before minutes of benchmark, not after.
    // Opened (manifest and indices read and checked) and let go: the runs open them again.
    for (const std::string& f : {forest, small})
      if (!f.empty()) fv::Forest::open(fv::openDataSource(f));
    if (!flyin.empty()) fv::CameraPath::load(flyin);
    const std::unique_ptr<fv::GlContext> gl = fv::makeHeadlessGl(s.width, s.height, "bench_render");
    if (!renderThreadPages) s.options.renderer.pageContext = gl->sharedContext();
    nlohmann::json j = {{"gl", gl->glDescription()},
                        {"forest", forest},
                        {"small", small},
                        {"width", s.width},
                        {"height", s.height},
                        {"tolerance_px", tolerance},
                        {"ram_budget_bytes", s.options.ramBudgetBytes},
                        {"gpu_budget_bytes", s.options.renderer.gpuBudgetBytes},
                        {"splats", tuning.splats},
                        {"cull_backfaces", s.options.renderer.cullBackFaces},
                        {"cluster_culling", s.options.renderer.clusterCulling},
                        {"page_worker", s.options.renderer.pageContext != nullptr}};
    std::printf("bench_render on %s, %dx%d, tolerance %.2f px, RAM %.0f MB, GPU %.0f MB, %s splats%s%s\n",
                gl->glDescription().c_str(), s.width, s.height, tolerance, ramMb, gpuMb, tuning.splats.c_str(),
                s.options.renderer.cullBackFaces ? ", back faces culled" : "",
                s.options.renderer.clusterCulling ? "" : ", no cluster culling");

    // 1. Cold fly-in first: the process is still small, so its RSS is the cleanest.
    j["rss_with_gl_context_bytes"] = fv::currentRssBytes();
    if (!flyin.empty()) {
      // At the fixed tolerance, then (with --frame-budget) holding the budget.
      for (const double budget : {0.0, frameBudget}) {
        dropPageCache(forest);
        Setup cold = s;
        cold.fps = 30.0;  // the fly-in at the real rate: every frame counts
        cold.options.frameBudgetMs = budget;
        cold.options.maxTolerancePx = maxTolerance;
        auto d = openDriver(cold, forest, tolerance);
        if (budget == 0.0) {
          j["rss_with_forest_open_bytes"] = fv::currentRssBytes();
          std::printf("RSS: %.1f MB with the GL context, %.1f MB with the forest's index loaded\n",
                      j["rss_with_gl_context_bytes"].get<double>() / 1048576.0, fv::currentRssBytes() / 1048576.0);
        }
        const fv::CameraPath path = flyinOf(*d, flyin);
        const std::string name = budget > 0 ? "flyin-cold-budget" : "flyin-cold";
        if (frameBudget > 0) cold.frames = "png";
        const fv::HeadlessSummary r = runPath(cold, *d, path, name, false);
        j[budget > 0 ? "flyin_cold_budget" : "flyin_cold"] = fv::summaryJson(r);
        char held[96] = "";
        if (budget > 0)
          std::snprintf(held, sizeof held, " holding %.0f ms: tolerance %.2f px on average, %.2f at most;", budget,
                        r.meanTolerancePx, r.maxTolerancePx);
        std::printf("cold fly-in%s %llu frames, median %.1f ms, p99 %.1f ms, p99/median %.2f, avg voxel %.2f px, max %.1f px, "
                    "%llu frames with the average voxel over the tolerance\n",
                    budget > 0 ? held : ":", (unsigned long long)r.frames, r.medianMs, r.p99Ms,
                    r.medianMs > 0 ? r.p99Ms / r.medianMs : 0.0, r.meanAvgProjPx, r.maxProjPx,
                    (unsigned long long)r.framesOverTolerance);
        std::printf("  RAM cache max %.1f MB of %.0f, GPU cache max %.1f MB, RSS beyond the RAM cache and the GPU cache's pages at most %.1f MB\n",
                    r.maxRamBytes / 1048576.0, ramMb, r.maxGpuBytes / 1048576.0, r.maxRssOverCachesBytes / 1048576.0);
        if (budget == 0.0 && frameBudget == 0.0) break;
      }
      if (frameBudget > 0) {
        // Each sampled frame of both cold runs against the same view settled (warm,
        // every node resident) at the fixed tolerance.
        auto warm = openDriver(s, forest, tolerance);
        warm->options().ramBudgetBytes = 8ull << 30;
        const fv::CameraPath path = flyinOf(*warm, flyin);
        fv::RenderTarget target(s.width, s.height);
        // PSNR of the mean squared error over the frames (identical frames count as 0
        // error, not as the metric's 100 dB cap), and the worst frame's.
        double mse[2] = {0, 0}, ssim[2] = {0, 0}, worst[2] = {100, 100};
        int n = 0;
        const std::uint64_t frames = std::min(j["flyin_cold"]["frames"].get<std::uint64_t>(),
                                              j["flyin_cold_budget"]["frames"].get<std::uint64_t>());
        for (std::uint64_t i = 0; i < frames; i += 10) {
          const double t = path.keys.front().t + double(i) / 30.0;
          char name[32];
          std::snprintf(name, sizeof name, "frame-%05llu.png", static_cast<unsigned long long>(i));
          warm->settle(path.at(t, s.width, s.height), target);
          const fv::Image ref = target.readColor();
          for (int k = 0; k < 2; ++k) {
            const fv::ImageError e =
                fv::compareImages(fv::readPng(s.out / (k ? "flyin-cold-budget" : "flyin-cold") / name), ref);
            mse[k] += e.mse;
            ssim[k] += e.ssim;
            worst[k] = std::min(worst[k], e.psnr);
          }
          ++n;
        }
        if (n > 0) {
          const auto db = [&](int k) { return mse[k] > 0 ? std::min(100.0, -10.0 * std::log10(mse[k] / n)) : 100.0; };
          j["flyin_error"] = {{"frames_compared", n},
                              {"fixed_psnr", db(0)},
                              {"fixed_worst_psnr", worst[0]},
                              {"fixed_ssim", ssim[0] / n},
                              {"budget_psnr", db(1)},
                              {"budget_worst_psnr", worst[1]},
                              {"budget_ssim", ssim[1] / n}};
          std::printf("fly-in error against the same views settled at %.2f px (%d frames): cold %.2f dB (worst %.2f) / SSIM "
                      "%.3f; cold holding %.0f ms %.2f dB (worst %.2f) / %.3f\n",
                      tolerance, n, db(0), worst[0], ssim[0] / n, frameBudget, db(1), worst[1], ssim[1] / n);
        }
      }
    }

    // 2-3. Warm overview orbits.
    nlohmann::json orbits = nlohmann::json::array();
    for (double dist : distances) {
      nlohmann::json o = {{"distance", dist}};
      auto big = openDriver(s, forest, tolerance);
      const fv::HeadlessSummary rb = runPath(s, *big, orbitOf(*big, dist), "orbit-" + std::to_string(dist) + "-large", true);
      big.reset();
      o["large"] = fv::summaryJson(rb);
      std::printf("orbit x%.1f, large: median %.1f ms, %.2fM primitives/frame, %.1fM primitives/s, avg voxel %.2f px, max %.1f px\n",
                  dist, rb.medianMs, rb.meanPrimitives / 1e6, rb.primitivesPerSecond / 1e6, rb.meanAvgProjPx, rb.maxProjPx);
      if (!small.empty()) {
        auto sm = openDriver(s, small, tolerance);
        const fv::HeadlessSummary rs = runPath(s, *sm, orbitOf(*sm, dist), "orbit-" + std::to_string(dist) + "-small", true);
        o["small"] = fv::summaryJson(rs);
        o["large_over_small_median_ms"] = rs.medianMs > 0 ? rb.medianMs / rs.medianMs : 0.0;
        std::printf("orbit x%.1f, small: median %.1f ms, %.2fM primitives/frame; large/small frame time %.2f\n", dist,
                    rs.medianMs, rs.meanPrimitives / 1e6, rs.medianMs > 0 ? rb.medianMs / rs.medianMs : 0.0);
      }
      orbits.push_back(o);
    }
    j["orbits"] = orbits;

    // 4. Tolerance against full resolution on sampled orbit views, both settled.
    if (views > 0) {
      nlohmann::json cmp = nlohmann::json::array();
      for (double dist : distances) {
        auto fvd = openDriver(s, forest, tolerance);
        auto full = openDriver(s, forest, 0.0, static_cast<std::uint64_t>(fullresGpuMb * 1048576.0));
        full->options().ramBudgetBytes = 8ull << 30;
        // Every leaf's every triangle, nothing culled but by the frustum: the model
        // drawn as a plain renderer would, beside full resolution with this one's culling.
        auto brute = openDriver(s, forest, 0.0, static_cast<std::uint64_t>(fullresGpuMb * 1048576.0));
        brute->options().ramBudgetBytes = 8ull << 30;
        brute->options().occlusionCulling = false;
        brute->options().renderer.clusterCulling = false;
        brute->options().renderer.cullBackFaces = false;  // also under --cull-backfaces
        const fv::CameraPath path = orbitOf(*fvd, dist);
        fv::RenderTarget target(s.width, s.height);
        double sumFv = 0, sumFull = 0, sumBrute = 0, psnr = 0, ssim = 0, cov = 0, brutePsnr = 0;
        std::uint64_t primsFv = 0, primsFull = 0, primsBrute = 0;
        for (int v = 0; v < views; ++v) {
          const fv::View view = path.at(path.duration() * v / views, s.width, s.height);
          std::uint64_t p = 0;
          sumFv += settledMs(*fvd, view, target, &p);
          primsFv += p;
          const fv::Image a = target.readColor();
          sumFull += settledMs(*full, view, target, &p);
          primsFull += p;
          const fv::Image b = target.readColor();
          sumBrute += settledMs(*brute, view, target, &p);
          primsBrute += p;
          brutePsnr += fv::compareImages(target.readColor(), b).psnr;  // culling is exact: ~the 100 dB cap
          const fv::ImageError e = fv::compareImages(a, b);
          psnr += e.psnr;
          ssim += e.ssim;
          cov += e.coverageError;
          if (v == 0) {
            fv::writePng(s.out / ("view0-x" + std::to_string(dist) + "-tolerance.png"), a);
            fv::writePng(s.out / ("view0-x" + std::to_string(dist) + "-fullres.png"), b);
          }
        }
        const double n = views;
        cmp.push_back({{"distance", dist},
                       {"views", views},
                       {"tolerance_ms", sumFv / n},
                       {"fullres_ms", sumFull / n},
                       {"speedup", sumFv > 0 ? sumFull / sumFv : 0.0},
                       {"tolerance_primitives", primsFv / n},
                       {"fullres_primitives", primsFull / n},
                       {"psnr_vs_fullres", psnr / n},
                       {"ssim_vs_fullres", ssim / n},
                       {"coverage_error_vs_fullres", cov / n},
                       {"all_triangles_ms", sumBrute / n},
                       {"all_triangles_primitives", primsBrute / n},
                       {"all_triangles_speedup", sumFv > 0 ? sumBrute / sumFv : 0.0},
                       {"all_triangles_psnr_vs_fullres", brutePsnr / n}});
        std::printf("full resolution x%.1f (%d views): %.1f ms / %.1f ms = %.1fx faster; %.2fM vs %.2fM primitives; "
                    "vs full res PSNR %.1f dB, SSIM %.3f, coverage error %.4f\n",
                    dist, views, sumFull / n, sumFv / n, sumFv > 0 ? sumFull / sumFv : 0.0, primsFv / n / 1e6,
                    primsFull / n / 1e6, psnr / n, ssim / n, cov / n);
        std::printf("  every triangle drawn, no culling but the frustum's: %.1f ms = %.1fx the tolerance's; %.2fM primitives; "
                    "vs full res PSNR %.1f dB\n",
                    sumBrute / n, sumFv > 0 ? sumBrute / sumFv : 0.0, primsBrute / n / 1e6, brutePsnr / n);
      }
      j["fullres"] = cmp;
    }
    // 5. The fly-in warm: a first pass fills caches that hold all it needs, the
    // second is timed. What it gives is the path's own spread of work (far views are
    // a few voxel nodes, the mid-range leaves); the cold run's p99 / median beyond it
    // is what streaming costs. Last, so that the RSS figures above are not of its
    // whole-model caches' heap (the peak RSS is taken before it too).
    j["peak_rss_bytes"] = fv::peakRssBytes();
    if (!flyin.empty()) {
      Setup warmSetup = s;
      warmSetup.fps = 30.0;
      warmSetup.options.ramBudgetBytes = 8ull << 30;
      warmSetup.options.renderer.gpuBudgetBytes = 8ull << 30;
      auto d = openDriver(warmSetup, forest, tolerance);
      const fv::CameraPath path = flyinOf(*d, flyin);
      runPath(warmSetup, *d, path, "flyin-warm-first", false);
      const fv::HeadlessSummary r = runPath(warmSetup, *d, path, "flyin-warm", false);
      j["flyin_warm"] = fv::summaryJson(r);
      std::printf("warm fly-in (the same path again, every node it needs cached): median %.1f ms, p99 %.1f ms, "
                  "p99/median %.2f, %llu frames with the average voxel over the tolerance\n",
                  r.medianMs, r.p99Ms, r.medianMs > 0 ? r.p99Ms / r.medianMs : 0.0,
                  (unsigned long long)r.framesOverTolerance);
    }
    // 6. The cold fly-in over HTTP: the same files through a server in this process,
    // its latency and link rate a network's.
    if (!flyin.empty() && httpLatency >= 0.0) {
      dropPageCache(forest);
      const fs::path dir = fs::weakly_canonical(forest);
      fv::test::HttpTestServer server(dir.parent_path());
      server.latencyMs = static_cast<int>(std::lround(httpLatency));
      server.bytesPerSecond = httpMbps * 1e6 / 8.0;
      Setup cold = s;
      cold.fps = 30.0;
      if (httpWorkers > 0) cold.options.ioWorkers = cold.options.remoteIoWorkers = httpWorkers;
      auto d = openDriver(cold, server.url() + "/" + dir.filename().string(), tolerance);
      const fv::CameraPath path = flyinOf(*d, flyin);
      const fv::HeadlessSummary r = runPath(cold, *d, path, "flyin-http", false);
      nlohmann::json h = fv::summaryJson(r);
      h["latency_ms"] = server.latencyMs.load();
      h["link_mbps"] = httpMbps;
      h["io_workers"] = d->store().fetch().workers();
      h["requests"] = server.requests.load();
      h["body_bytes"] = server.bodyBytes.load();
      j["flyin_http"] = h;
      char link[48] = "unlimited";
      if (httpMbps > 0) std::snprintf(link, sizeof link, "%.0f Mbit/s", httpMbps);
      std::printf("cold fly-in over HTTP (%.0f ms before each response, %s, %d I/O workers): median %.1f ms, p99 %.1f ms, "
                  "p99/median %.2f, %llu frames with the average voxel over the tolerance, %.1f MB in %llu requests\n",
                  double(server.latencyMs.load()), link, d->store().fetch().workers(), r.medianMs, r.p99Ms, r.medianMs > 0 ? r.p99Ms / r.medianMs : 0.0,
                  (unsigned long long)r.framesOverTolerance, double(server.bodyBytes.load()) / 1048576.0,
                  (unsigned long long)server.requests.load());
    }
    if (!jsonOut.empty()) fv::writeFileAtomically(jsonOut, j.dump(2) + "\n");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_render: error: %s\n", e.what());
    return 1;
  }
}
