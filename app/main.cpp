// farvoxels [FOREST.fvf ...] [--scene S.json] [options]          interactive window
// farvoxels --headless ... --camera-path P.json|orbit --out DIR    bench mode
// Out-of-core view-dependent rendering of Far Voxels forests (paper §5).

#include "FrameDriver.h"
#include "GlWindow.h"
#include "HeadlessRun.h"
#include "OrbitController.h"
#include "ProgressLine.h"
#include "RendererFlags.h"
#include "StopOnSignal.h"

#include <fv/core/AtomicFile.h>
#include <fv/core/CommandLine.h>
#include <fv/core/Error.h>
#include <fv/core/Text.h>
#include <fv/core/MemoryPolicy.h>
#include <fv/core/ProcessStats.h>
#include <fv/image/Image.h>
#include <fv/scene/CameraPath.h>

#include <CLI/CLI.hpp>
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace {

// The largest frame side, --width and --height's bound (llvmpipe's and most GPUs'
// largest texture).
constexpr int kMaxFrameSide = 16384;

struct Input {
  double lastX = 0, lastY = 0;
  bool lastLeft = false, lastRight = false;  // the buttons at the last frame
  double wheel = 0;
  bool refresh = false;  // the window system asks for the picture again (exposed)
  // Key events since the last frame, from the callback, in order: a tap shorter than
  // a slow frame still counts (polling glfwGetKey would miss it), and so does each
  // of several taps within one frame (at llvmpipe's 10 Hz a quick "- - -" is one
  // frame's events).
  struct Key {
    int key, mods;
    bool repeat;  // held down: the keys that step a value step again; toggles do not
  };
  std::vector<Key> keys;
};

// The next farvoxels-N.png in dir that does not exist yet: screenshots of an earlier
// session are never overwritten.
std::string nextScreenshotPath(const std::string& dir, int& counter) {
  for (;; ++counter) {
    const std::string path = dir + "/farvoxels-" + std::to_string(counter) + ".png";
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
      ++counter;
      return path;
    }
  }
}

// The window's loop until Esc, the window closed (0), or Ctrl-C, TERM, HUP (130).
int runInteractive(fv::GlWindow& window, fv::FrameDriver& driver, const std::string& screenshotDir) {
  const fv::StopOnSignal stop;
  fv::OrbitController orbit;
  glm::dvec3 lo, hi;
  fv::sceneBounds(driver.scene(), &lo, &hi);
  auto home = [&] {
    int fw = 0, fh = 0;
    window.framebufferSize(&fw, &fh);
    orbit.home(lo, hi, fw, fh);
  };
  home();
  Input in;
  GLFWwindow* w = window.handle();
  glfwSetWindowUserPointer(w, &in);
  glfwSetScrollCallback(w, [](GLFWwindow* win, double, double dy) {
    static_cast<Input*>(glfwGetWindowUserPointer(win))->wheel += dy;
  });
  glfwSetKeyCallback(w, [](GLFWwindow* win, int key, int, int action, int mods) {
    if (action == GLFW_RELEASE) return;
    if (key == GLFW_KEY_ESCAPE) glfwSetWindowShouldClose(win, GLFW_TRUE);
    static_cast<Input*>(glfwGetWindowUserPointer(win))->keys.push_back({key, mods, action == GLFW_REPEAT});
  });
  glfwSetWindowRefreshCallback(w, [](GLFWwindow* win) { static_cast<Input*>(glfwGetWindowUserPointer(win))->refresh = true; });
  fv::RenderTarget target(16, 16);
  int shots = 0;
  // Still: once the cut has settled (FrameDriver::settle's test, three frames in a
  // row) and nothing moved, each frame would draw the same picture again, keeping
  // the cores busy for nothing (a minimized window spun on the event poll): the loop
  // waits for input instead, waking twice a second for Ctrl-C.
  constexpr int kStillFrames = 3;
  int still = 0, shownW = 0, shownH = 0;
  double lastFrameSeconds = 0.0;
  double budgetOff = driver.options().frameBudgetMs > 0 ? driver.options().frameBudgetMs : 1000.0 / 30.0;
  float lodErrorOff = driver.options().renderer.leafLodError > 0 ? driver.options().renderer.leafLodError
                                                                  : fv::RendererOptions{}.leafLodError;
  double fpsTime = fv::wallSeconds();
  int fpsFrames = 0;
  while (!window.shouldClose() && !fv::stopSignalled()) {
    if (still >= kStillFrames) {
      // A node a server failed is asked for again once its wait is over: a frame then
      // (one whose wait ended before the last frame had its chance).
      const double retry = driver.nextRetrySeconds();
      glfwWaitEventsTimeout(retry > lastFrameSeconds ? std::clamp(retry - fv::wallSeconds(), 0.01, 0.5) : 0.5);
      if (retry > lastFrameSeconds && retry <= fv::wallSeconds()) in.refresh = true;
    } else {
      glfwPollEvents();
    }
    double x, y;
    glfwGetCursorPos(w, &x, &y);
    const bool left = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
    const bool right = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS;
    const bool shift = glfwGetKey(w, GLFW_KEY_LEFT_SHIFT) == GLFW_PRESS || glfwGetKey(w, GLFW_KEY_RIGHT_SHIFT) == GLFW_PRESS;
    int fw, fh;
    window.framebufferSize(&fw, &fh);
    const bool dragged = ((left && in.lastLeft) || (right && in.lastRight)) && (x != in.lastX || y != in.lastY);
    if ((dragged || in.wheel != 0 || !in.keys.empty() || in.refresh || fw != shownW || fh != shownH) && still > 0) {
      if (still >= kStillFrames) fpsTime = fv::wallSeconds(), fpsFrames = 0;  // the wait is no frame time
      still = 0;
    }
    in.refresh = false;
    // Only a drag moves the view: on the frame a button goes down, the pointer's last
    // position is wherever it was before the press (a click would swing the view).
    if (left && in.lastLeft && !shift) orbit.orbit(x - in.lastX, y - in.lastY);
    if ((right && in.lastRight) || (left && in.lastLeft && shift)) orbit.pan(x - in.lastX, y - in.lastY, fh);
    in.lastX = x;
    in.lastY = y;
    in.lastLeft = left;
    in.lastRight = right;
    if (in.wheel != 0) {
      orbit.dolly(in.wheel);
      in.wheel = 0;
    }
    std::vector<Input::Key> keys;
    keys.swap(in.keys);
    fv::DriverOptions& o = driver.options();
    bool shoot = false;  // P: one screenshot of this frame, however often pressed
    for (const Input::Key& k : keys) {
      const bool shifted = k.mods & GLFW_MOD_SHIFT;
      // [ and ] halve and double the RAM cache budget, with shift the GPU cache's: the
      // caches shrink to a new budget at the next frame.
      std::uint64_t& budget = shifted ? o.renderer.gpuBudgetBytes : o.ramBudgetBytes;
      switch (k.key) {  // the keys that step a value, held down too
        // Finer past 1/8 px is full resolution (0), and coarser from there 1/8 px again.
        case GLFW_KEY_EQUAL:
        case GLFW_KEY_KP_ADD: o.tolerancePx = o.tolerancePx / 1.25 < 0.125 ? 0.0 : o.tolerancePx / 1.25; break;
        case GLFW_KEY_MINUS:
        case GLFW_KEY_KP_SUBTRACT: o.tolerancePx = o.tolerancePx > 0.0 ? std::min(o.tolerancePx * 1.25, 64.0) : 0.125; break;
        case GLFW_KEY_LEFT_BRACKET: budget = std::max<std::uint64_t>(budget / 2, 8ull << 20); break;
        case GLFW_KEY_RIGHT_BRACKET: budget = std::min<std::uint64_t>(budget * 2, 1ull << 40); break;
        default: break;
      }
      if (k.repeat) continue;
      switch (k.key) {
        case GLFW_KEY_G:  // hold the frame rate (the --frame-budget, or 30 Hz) by coarsening the tolerance
          if (o.frameBudgetMs > 0) {
            budgetOff = o.frameBudgetMs;
            o.frameBudgetMs = 0;
          } else {
            o.frameBudgetMs = budgetOff;
          }
          break;
        case GLFW_KEY_C: o.renderer.classColors = !o.renderer.classColors; break;
        case GLFW_KEY_B: o.renderer.showBoxes = !o.renderer.showBoxes; break;
        case GLFW_KEY_F: o.frozen = !o.frozen; break;
        case GLFW_KEY_O: o.occlusionCulling = !o.occlusionCulling; break;
        case GLFW_KEY_H: o.renderer.fillHoles = !o.renderer.fillHoles; break;
        case GLFW_KEY_K: o.renderer.cullBackFaces = !o.renderer.cullBackFaces; break;
        case GLFW_KEY_U: o.renderer.clusterCulling = !o.renderer.clusterCulling; break;
        case GLFW_KEY_L:  // leaf levels off, and back on at the share given (or the default)
          if (o.renderer.leafLodError > 0) lodErrorOff = o.renderer.leafLodError;
          o.renderer.leafLodError = o.renderer.leafLodError > 0 ? 0.0f : lodErrorOff;
          break;
        case GLFW_KEY_S:
          o.renderer.splats = o.renderer.splats == fv::SplatPath::Compute ? fv::SplatPath::Points : fv::SplatPath::Compute;
          break;
        case GLFW_KEY_HOME: home(); break;
        case GLFW_KEY_P: shoot = true; break;
        default: break;
      }
    }
    if (fw <= 0 || fh <= 0) {  // minimized: nothing to draw until it is shown again
      still = kStillFrames;
      shownW = fw, shownH = fh;
      continue;
    }
    if (still >= kStillFrames) continue;
    // A window wider or taller than a frame may be (a desktop over several screens)
    // is drawn at the largest frame of its shape and scaled up by the blit.
    const double fit = std::min({1.0, double(kMaxFrameSide) / fw, double(kMaxFrameSide) / fh});
    const int rw = std::max(1, int(fw * fit)), rh = std::max(1, int(fh * fit));
    target.resize(rw, rh);
    const fv::FrameStats s = driver.frame(orbit.view(rw, rh), target);
    target.blitToWindow(fw, fh);
    window.swap();
    shownW = fw, shownH = fh;
    // Quiet: the cut settled (FrameStats::settled) and a frame budget that holds its
    // tolerance.
    lastFrameSeconds = fv::wallSeconds();
    const bool quiet = s.settled() && driver.nextTolerance() == s.tolerancePx;
    still = quiet ? still + 1 : 0;
    if (shoot) {
      const std::string path = nextScreenshotPath(screenshotDir, shots);
      fv::writePng(path, target.readColor());
      std::printf("farvoxels: screenshot %s\n", path.c_str());
      std::fflush(stdout);  // seen at once also when stdout is a file or a pipe
    }
    ++fpsFrames;
    // The title: every half second while drawing, and on the frame that goes still
    // (its figures are the settled cut's; "still" in place of a rate no frame has).
    const bool nowStill = still == kStillFrames;
    if (nowStill || fv::wallSeconds() - fpsTime > 0.5) {
      char budgetText[64] = "";
      if (o.frameBudgetMs > 0 && o.tolerancePx > 0 && o.maxTolerancePx <= o.tolerancePx)
        std::snprintf(budgetText, sizeof budgetText, " (budget %.0f ms: nothing to coarsen, max %.2f)", o.frameBudgetMs,
                      o.maxTolerancePx);
      else if (o.frameBudgetMs > 0 && o.tolerancePx > 0)
        std::snprintf(budgetText, sizeof budgetText, " (budget %.0f ms, floor %.2f)", o.frameBudgetMs, o.tolerancePx);
      else if (o.frameBudgetMs > 0)
        std::snprintf(budgetText, sizeof budgetText, " (no budget at full resolution)");
      char toleranceText[48] = "full resolution";
      if (s.tolerancePx > 0) std::snprintf(toleranceText, sizeof toleranceText, "tolerance %.2f px", s.tolerancePx);
      char rateText[32] = "still";
      if (!nowStill) std::snprintf(rateText, sizeof rateText, "%.1f fps", fpsFrames / (fv::wallSeconds() - fpsTime));
      char text[448];
      std::snprintf(text, sizeof text,
                    "farvoxels — %s, %.0f ms, %llu primitives, %s%s, RAM %.0f/%.0f MB, GPU "
                    "%.0f/%.0f MB%s%s%s%s%s%s%s%s [%s]",
                    rateText, s.ms, static_cast<unsigned long long>(s.primitives()),
                    toleranceText, budgetText, s.ramBytes / 1048576.0, o.ramBudgetBytes / 1048576.0, s.gpuBytes / 1048576.0,
                    o.renderer.gpuBudgetBytes / 1048576.0, o.frozen ? ", frozen" : "", o.occlusionCulling ? "" : ", no occlusion culling",
                    o.renderer.classColors ? ", classes" : "", o.renderer.showBoxes ? ", node boxes" : "", o.renderer.fillHoles ? "" : ", holes unfilled", o.renderer.cullBackFaces ? ", back faces culled" : "",
                    o.renderer.clusterCulling ? "" : ", no cluster culling", o.renderer.leafLodError > 0 ? "" : ", no leaf levels",
                    o.renderer.splats == fv::SplatPath::Compute ? "compute splats" : "GL_POINTS");
      glfwSetWindowTitle(w, text);
      fpsTime = fv::wallSeconds();
      fpsFrames = 0;
    }
  }
  return fv::stopSignalled() ? 130 : 0;
}

// A frame's buffers (colour, depth, the splat passes' depths and sums, their
// read-backs, the depth pyramid) take about 28 bytes a pixel (7.6 GB measured at
// 16384 x 16384), twice that while a frame is written out: past the memory there
// is, the kernel would kill the run mid-way.
void checkFrameMemory(int width, int height, bool writesFrames) {
  const double need = double(width) * double(height) * 28.0 * (writesFrames ? 2.0 : 1.0);
  const std::uint64_t available = fv::availableMemoryBytes();
  if (available > 0 && need > double(available))
    throw fv::Error(std::to_string(width) + "x" + std::to_string(height) + " frames need about " +
                    std::to_string(static_cast<long long>(need / 1e9 + 0.5)) + " GB, more than the " +
                    std::to_string(static_cast<long long>(double(available) / 1e9)) + " GB available");
}

}  // namespace

int main(int argc, char** argv) {
  fv::retainFreedMemory();
  CLI::App app{"farvoxels: view-dependent out-of-core rendering of Far Voxels forests"};
  std::vector<std::string> forests;
  std::string scenePath, pathArg, out, frames, screenshot;
  bool headless = false, classes = false, boxes = false, noOcclusion = false, quiet = false, glDebug = false,
       settle = false, row = false;
  fv::RendererFlags tuning;
  int width = 1024, height = 768, maxFrames = -1, warmup = 0, ioWorkers = fv::DriverOptions{}.ioWorkers;
  double tolerance = 1.0, frameBudget = 0.0, maxTolerance = fv::DriverOptions{}.maxTolerancePx, fps = 30.0, ramMb = 1024, gpuMb = 512, uploadMb = 48;
  app.add_option("forests", forests, "forests to open (NAME.fvf), each an instance at the origin");
  app.add_option("--scene", scenePath, "scene file (JSON): forests with transforms");
  app.add_flag("--row", row, "stand the forests given on the command line side by side along x instead of all at the origin");
  CLI::Option* headlessFlag = app.add_flag("--headless", headless, "no window: render --camera-path and write --out");
  // The bench mode's own options: the window and --screenshot would ignore them, so
  // they are refused there rather than taken and dropped.
  app.add_option("--camera-path", pathArg, "headless: camera path (JSON) or 'orbit' (10 s around the scene)")->needs(headlessFlag);
  app.add_option("--out", out, "headless: output directory (stats.csv, summary.json, frames)")->needs(headlessFlag);
  app.add_option("--frames", frames, "headless: also write every frame")->check(CLI::IsMember({"png", "exr"}))->needs(headlessFlag);
  app.add_option("--fps", fps, "headless: frames per second of path time")->check(CLI::Range(1.0, 1000.0))->needs(headlessFlag);
  app.add_option("--max-frames", maxFrames, "headless: stop after this many frames")->check(fv::cli::range(1, fv::cli::kNoBound))->needs(headlessFlag);
  app.add_option("--warmup", warmup, "headless: render the first view this often before recording")
      ->check(fv::cli::nonNegative())
      ->needs(headlessFlag);
  app.add_flag("--settle", settle, "headless: render the first view until its cut is complete before recording (warm caches)")
      ->needs(headlessFlag);
  app.add_option("--width", width, "window or frame width, pixels")->check(CLI::Range(16, kMaxFrameSide));
  app.add_option("--height", height, "window or frame height, pixels")->check(CLI::Range(16, kMaxFrameSide));
  app.add_option("--tolerance", tolerance, "pixel tolerance (projected voxel size); 0 = full resolution")->check(CLI::Range(0.0, 1000.0));
  app.add_option("--frame-budget", frameBudget,
                 "hold frames to about this many ms by coarsening the tolerance (never below --tolerance); 0: off")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--max-tolerance", maxTolerance, "the coarsest tolerance --frame-budget may use, px")->check(CLI::Range(0.01, 1000.0));
  app.add_option("--ram-cache", ramMb, "RAM cache budget, MB")->check(CLI::Range(1.0, 1e7));
  app.add_option("--gpu-cache", gpuMb, "GPU cache budget, MB")->check(CLI::Range(1.0, 1e7));
  app.add_option("--upload", uploadMb, "GPU upload budget per frame, MB")->check(CLI::Range(0.1, 1e6));
  app.add_option("--io-workers", ioWorkers, "threads that read, decode and check nodes")->check(CLI::Range(1, 64));
  int remoteIoWorkers = fv::DriverOptions{}.remoteIoWorkers;
  app.add_option("--remote-io-workers", remoteIoWorkers, "at least this many I/O workers when a forest is read over HTTP")
      ->check(CLI::Range(1, 64));
  tuning.add(app);
  app.add_flag("--classes", classes, "colour by primitive class: red K2, yellow K1, white triangles");
  app.add_flag("--boxes", boxes, "outline the boxes of drawn nodes");
  app.add_flag("--no-occlusion", noOcclusion, "no occlusion culling");
  app.add_option("--screenshot", screenshot, "render the framing view until its cut is complete, write it to this PNG and exit");
  app.add_flag("-q,--quiet", quiet, "no progress output");
  app.add_flag("--gl-debug", glDebug, "print GL debug messages");
  if (const auto status = fv::cli::parse(app, argc, argv, "farvoxels")) return *status;
  try {
    if (forests.empty() && scenePath.empty()) throw fv::Error("nothing to show: give forests or --scene");
    if (headless && (pathArg.empty() || out.empty())) throw fv::Error("--headless needs --camera-path and --out");
    if (headless && !screenshot.empty()) throw fv::Error("--screenshot renders one frame and exits: not with --headless");
    if (frameBudget > 0 && tolerance <= 0) throw fv::Error("--frame-budget needs a --tolerance above 0: full resolution has nothing to coarsen");
    if (frameBudget > 0 && maxTolerance < tolerance) throw fv::Error("--max-tolerance must be at least --tolerance");
    if (!screenshot.empty()) {
      fv::checkOutputFile(screenshot);
      fv::refuseInsideForest(screenshot);
      if (fv::lowercaseExtension(screenshot) != ".png") throw fv::errorInFile(screenshot, "the screenshot must be a .png file");
    }
    checkFrameMemory(width, height, !frames.empty() || !screenshot.empty());
    fv::DriverOptions o;
    o.tolerancePx = tolerance;
    o.frameBudgetMs = frameBudget;
    o.maxTolerancePx = maxTolerance;
    o.occlusionCulling = !noOcclusion;
    o.ramBudgetBytes = static_cast<std::uint64_t>(ramMb * 1048576.0);
    o.targetFps = fps;
    o.ioWorkers = ioWorkers;
    o.remoteIoWorkers = remoteIoWorkers;
    o.renderer.gpuBudgetBytes = static_cast<std::uint64_t>(gpuMb * 1048576.0);
    o.renderer.uploadBytesPerFrame = static_cast<std::uint64_t>(uploadMb * 1048576.0);
    tuning.apply(o);
    o.renderer.classColors = classes;
    o.renderer.showBoxes = boxes;
    // Load what is to be shown before opening a window: bad input fails fast. The
    // driver then takes it over, so every forest is opened once.
    fv::Scene scene;
    fv::ForestLibrary library;
    if (!scenePath.empty()) fv::loadScene(scenePath, scene, library);
    std::vector<fv::Entity> added;
    for (const auto& f : forests) added.push_back(fv::addForest(scene, library, f));
    if (scene.forests.size() == 0) throw fv::errorInFile(scenePath, "nothing to show: the scene has no instances");
    if (row) fv::layOutInRow(scene, added);
    fv::propagateTransforms(scene);
    // Nothing here shows a hidden instance again: a scene of only those draws nothing.
    if (fv::gatherInstances(scene).empty())
      throw fv::errorInFile(scenePath, "nothing to show: every instance of the scene is \"visible\": false");
    // A scene's instances were checked as it loaded; a forest given by its path is
    // drawn where its own coordinates put it (or where --row moved it).
    for (const fv::Entity e : added) {
      const fv::Forest& f = *scene.forests.get(e)->forest;
      if (const std::string bad = fv::placementProblem(scene.world.get(e)->matrix, f); !bad.empty())
        throw fv::errorInFile(f.source().location(), row ? bad + " (where --row puts it)" : bad);  // a URL's password shown as ***
    }

    // A window to show frames in; headless runs and screenshots need only a context.
    std::unique_ptr<fv::GlWindow> shown;
    std::unique_ptr<fv::GlContext> hidden;
    if (headless || !screenshot.empty()) hidden = fv::makeHeadlessGl(width, height, "farvoxels", glDebug);
    else shown = std::make_unique<fv::GlWindow>(width, height, "farvoxels", true, glDebug);
    fv::GlContext& gl = shown ? static_cast<fv::GlContext&>(*shown) : *hidden;
    o.renderer.pageContext = gl.sharedContext();
    fv::FrameDriver driver(o, [&](const std::string& m) {
      fv::endProgressLine();
      std::fprintf(stderr, "farvoxels: %s\n", m.c_str());
    });
    driver.scene() = std::move(scene);
    driver.library() = std::move(library);
    glm::dvec3 lo, hi;
    fv::sceneBounds(driver.scene(), &lo, &hi);

    if (!screenshot.empty()) {
      // A settled frame of the framing view: render until nothing is in flight.
      fv::RenderTarget target(width, height);
      const fv::View v = fv::OrbitController::homeView(lo, hi, width, height);  // the window's Home view
      const fv::FrameStats s = driver.settle(v, target);
      fv::writePng(screenshot, target.readColor());
      std::printf("farvoxels: screenshot %s (%s; %llu primitives, %.1f ms)\n", screenshot.c_str(),
                  gl.glDescription().c_str(), static_cast<unsigned long long>(s.primitives()), s.ms);
      return 0;
    }
    if (headless) {
      const fv::CameraPath path =
          pathArg == "orbit" ? fv::CameraPath::orbit(lo, hi) : fv::CameraPath::load(pathArg, lo, hi);
      fv::RenderTarget target(width, height);
      fv::HeadlessOptions ho;
      ho.out = out;
      ho.width = width;
      ho.height = height;
      ho.fps = fps;
      ho.frames = frames;
      ho.maxFrames = maxFrames;
      ho.warmup = warmup;
      ho.settle = settle;
      ho.quiet = quiet;
      ho.stopOnSignal = true;
      ho.gl = gl.glDescription();
      const fv::HeadlessSummary s = fv::runCameraPath(driver, target, path, ho);
      if (s.interrupted) {
        std::fprintf(stderr, "farvoxels: interrupted after %llu frames; %s/stats.csv and summary.json hold them\n",
                     static_cast<unsigned long long>(s.frames), out.c_str());
        return 130;
      }
      if (!quiet)
        std::printf("farvoxels: %llu frames, median %.1f ms, p99 %.1f ms, %.1fM primitives/s, avg voxel %.2f px, "
                    "tolerance %.2f px on average, %.2f at most (%s)\n",
                    static_cast<unsigned long long>(s.frames), s.medianMs, s.p99Ms, s.primitivesPerSecond / 1e6,
                    s.meanAvgProjPx, s.meanTolerancePx, s.maxTolerancePx, gl.glDescription().c_str());
      return 0;
    }
    return runInteractive(*shown, driver, std::filesystem::current_path().string());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "farvoxels: error: %s\n", e.what());
    return 1;
  }
}
