// fv-bench --model MESH --forest NAME.fvf --camera-path P.json|orbit --tolerances 0.5,1,2,4,8 --out DIR
// Speed against error. For sampled frames of each camera path it renders
//   the ground truth: Embree ray casting of the original triangles, 4x4 per pixel;
//   farvoxels at each tolerance, and at full resolution (every leaf);
//   meshopt_simplify and meshopt_simplifySloppy of the whole model, simplified to the
//     primitives farvoxels drew at that tolerance, drawn with the same GL shading;
//   an Embree ray cast at 1 ray per pixel (interactive ray tracing, timed);
// and writes DIR/results.csv (one row per path, tolerance and method, averaged over
// the sampled frames), DIR/report.md (with each tolerance's resolution limit: the
// reference averaged over T x T pixel blocks) and PNG plots of error against frame
// time and against primitives. Frames are timed warm: each view is rendered until its cut is
// complete, then the median of three frames is taken.

#include "../support/GlMeshRenderer.h"
#include "../support/MeshModel.h"
#include "../support/Plot.h"
#include "../support/RayCastReference.h"

#include "FrameDriver.h"
#include "GlContext.h"
#include "ProgressLine.h"
#include "RendererFlags.h"
#include "StopOnSignal.h"

#include <fv/core/CommandLine.h>
#include <fv/core/AtomicFile.h>
#include <fv/core/Error.h>
#include <fv/core/MadeDirectories.h>
#include <fv/core/MemoryPolicy.h>
#include <fv/core/ProcessStats.h>
#include <fv/format/ForestManifest.h>
#include <fv/image/Image.h>
#include <fv/image/ImageMetrics.h>
#include <fv/scene/CameraPath.h>
#include <fv/stage/InputFormat.h>
#include <fv/stage/Stager.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <set>
#include <sstream>

namespace {

namespace fs = std::filesystem;

// One method at one tolerance on one path, summed over the sampled frames.
struct Result {
  std::string path, method;
  double tolerance = 0;
  int frames = 0;
  double ms = 0, primitives = 0, psnr = 0, ssim = 0, coverage = 0;
  void add(double frameMs, double prims, const fv::ImageError& e) {
    ++frames;
    ms += frameMs;
    primitives += prims;
    psnr += e.psnr;
    ssim += e.ssim;
    coverage += e.coverageError;
  }
  double mean(double v) const { return frames ? v / frames : 0.0; }
};

// Ctrl-C, TERM or HUP during a run: thrown at the next step, so that the output
// directory is left as the previous run wrote it.
struct Interrupted {};

class Progress {
 public:
  Progress(std::size_t total, bool quiet) : mTotal(std::max<std::size_t>(total, 1)), mQuiet(quiet) {}
  void step(const std::string& what) {
    if (fv::stopSignalled()) throw Interrupted{};
    ++mDone;
    // Redrawn at every step on a terminal; into a log, a line every 5 s and the last.
    if (mQuiet || (!fv::progressRedraws() && fv::wallSeconds() - mLastLine < 5.0 && mDone < mTotal)) return;
    const int width = 30, filled = static_cast<int>(width * mDone / mTotal);
    char text[160];
    std::snprintf(text, sizeof text, "[%s%s] %3d%%  %-60.60s", std::string(filled, '#').c_str(),
                  std::string(width - filled, '.').c_str(), static_cast<int>(100 * mDone / mTotal), what.c_str());
    fv::showProgressLine(text);
    mLastLine = fv::wallSeconds();
  }
  void finish() { fv::endProgressLine(); }

 private:
  std::size_t mTotal, mDone = 0;
  bool mQuiet;
  double mLastLine = -1e9;
};

double median3(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Warm timing of the engine: settle the view, then the median of three frames.
double timedFrame(fv::FrameDriver& d, const fv::View& v, fv::RenderTarget& target, double* prims) {
  d.settle(v, target, 400, &fv::stopSignalled());
  if (fv::stopSignalled()) throw Interrupted{};
  std::vector<double> ms;
  for (int i = 0; i < 3; ++i) {
    const fv::FrameStats s = d.frame(v, target);
    ms.push_back(s.ms);
    *prims = double(s.primitives());
  }
  return median3(ms);
}

// Every pixel replaced by the mean of its k x k block (partial blocks at the right
// and bottom edges): the reference as primitives of k pixels, each perfectly shaded,
// would show it. A voxel cut at tolerance k cannot hold detail finer than that.
fv::Image blockAverage(const fv::Image& in, int k) {
  fv::Image out(in.width, in.height);
  for (int by = 0; by < in.height; by += k)
    for (int bx = 0; bx < in.width; bx += k) {
      const int x1 = std::min(in.width, bx + k), y1 = std::min(in.height, by + k);
      glm::vec4 sum(0.0f);
      for (int y = by; y < y1; ++y)
        for (int x = bx; x < x1; ++x) sum += in.at(x, y);
      const glm::vec4 mean = sum / float((x1 - bx) * (y1 - by));
      for (int y = by; y < y1; ++y)
        for (int x = bx; x < x1; ++x) out.at(x, y) = mean;
    }
  return out;
}

// A frame's squared error split by what drew each pixel, read off the same view drawn
// in class colours (fv::kClassTintK1 / K2 / Triangles: yellow, red, white; shading
// scales the channels alike, so the ratios below hold at every light level, and a
// blend of K1 and K2 splats goes to the one it leans to). Where the error comes
// from: the classes to improve first.
enum PixelClass { kK1, kK2, kTriangles, kEmpty, kMixed, kClasses };
const char* const kClassNames[kClasses] = {"K1 voxels", "K2 voxels", "triangles", "empty", "mixed"};

struct ClassSplit {
  double se[kClasses] = {};
  double pixels[kClasses] = {};
  void add(const fv::Image& img, const fv::Image& classes, const fv::Image& ref) {
    for (std::size_t i = 0; i < img.pixels.size(); ++i) {
      const glm::vec4 c = classes.pixels[i];
      PixelClass k = kMixed;
      if (c.a < 0.5f) k = kEmpty;
      else if (c.r > 1.6f * c.g && c.r > 1.6f * c.b) k = kK2;
      else if (c.r > 1.6f * c.b && c.g > 1.6f * c.b) k = kK1;
      else if (std::max({c.r, c.g, c.b}) < 1.15f * std::min({c.r, c.g, c.b}) + 1e-3f) k = kTriangles;
      se[k] += fv::pixelSquaredError(img.pixels[i], ref.pixels[i]);
      pixels[k] += 1.0;
    }
  }
};

std::string fmt(double v, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

// A tolerance as the user gave it: `decimals` where they say it exactly (1.00, 0.50),
// else the fewest digits that do, so that 0.125 and 0.12, or 0.0004 and 0.0003, keep
// their rows and image names apart.
std::string tolText(double t, int decimals) {
  const std::string fixed = fmt(t, decimals);
  if (std::strtod(fixed.c_str(), nullptr) == t) return fixed;
  char b[64];
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(b, sizeof b, "%.*g", digits, t);
    if (std::strtod(b, nullptr) == t) break;
  }
  return b;
}

// What a path's results are named by: its file's stem, or "orbit".
std::string pathNameOf(const std::string& pathArg) {
  return pathArg == "orbit" ? "orbit" : fs::path(pathArg).stem().string();
}

// A results.csv cell (RFC 4180): quoted where a comma, a quote or a line break in it
// would split or end the row.
std::string csvField(const std::string& v) {
  if (v.find_first_of(",\"\r\n") == std::string::npos) return v;
  std::string q = "\"";
  for (char c : v) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// Moves a finished file into place, replacing what had its name; across file systems
// (an images/ that links elsewhere) by a copy.
void moveInto(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (ec == std::errc::cross_device_link) {
    ec.clear();
    fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
    if (!ec) fs::remove(from, ec);
  }
  if (ec) throw fv::errorInFile(to, "cannot write: " + ec.message());
}

// The finished run's files from its staging folder into `out`: the pictures first,
// then an earlier run's pictures that this run did not replace (by the names this
// tool gives them, PATH-0-METHOD[-TOLERANCE].png; anything else there is the user's)
// are removed, then results.csv and the plots, report.md last. A move that fails
// leaves the staging folder for what was not moved, and says so.
void commitRun(const fs::path& stage, const std::string& out) {
  const fs::path images = fs::path(out) / "images";
  try {
    fs::create_directories(images);
    std::set<std::string> fresh;
    for (const auto& e : fs::directory_iterator(stage / "images")) {
      moveInto(e.path(), images / e.path().filename());
      fresh.insert(e.path().filename().string());
    }
    static const std::regex ours(R"(.+-0-(reference|fullres|(farvoxels|meshopt_simplify|meshopt_sloppy)-[0-9.e+-]+)\.png)");
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(images, ec)) {
      const std::string n = e.path().filename().string();
      if (!fresh.count(n) && std::regex_match(n, ours)) {
        std::error_code rec;
        fs::remove(e.path(), rec);
        if (rec) std::fprintf(stderr, "fv-bench: warning: %s: cannot remove: %s\n", e.path().c_str(), rec.message().c_str());
      }
    }
    for (const auto& e : fs::directory_iterator(stage))
      if (e.is_regular_file() && e.path().filename() != "report.md") moveInto(e.path(), fs::path(out) / e.path().filename());
    moveInto(stage / "report.md", fs::path(out) / "report.md");
  } catch (const std::exception& e) {
    throw fv::Error(std::string(e.what()) + "; what was not moved is in " + stage.string());
  }
  std::error_code ec;
  fs::remove_all(stage, ec);
}

}  // namespace

int main(int argc, char** argv) {
  fv::retainFreedMemory();
  CLI::App app{"fv-bench: speed against error of farvoxels and its peers on camera paths"};
  std::string model, forest, out, name;
  std::vector<std::string> paths;
  std::vector<double> tolerances{0.5, 1, 2, 4, 8};
  int samples = 6, width = 1024, height = 768, supersample = 4, msaa = 1;
  fv::RendererFlags tuning;  // farvoxels' own
  double ramMb = 4096, gpuMb = 4096;
  bool noMeshopt = false, quiet = false;
  app.add_option("--model", model, "the original model (.ply .obj .stl .off .gltf .glb)")->required();
  app.add_option("--forest", forest, "its forest (NAME.fvf, built by fv-build from the model)")->required();
  app.add_option("--camera-path", paths, "camera path (JSON) or 'orbit'; repeat for several")->required();
  app.add_option("--tolerances", tolerances, "pixel tolerances")->delimiter(',')->check(fv::cli::positive());
  app.add_option("--out", out, "output directory: results.csv, report.md, plots")->required();
  app.add_option("--samples", samples, "frames sampled evenly along each path")->check(CLI::Range(1, 1000));
  app.add_option("--width", width, "frame width, pixels")->check(CLI::Range(16, 8192));
  app.add_option("--height", height, "frame height, pixels")->check(CLI::Range(16, 8192));
  app.add_option("--supersample", supersample, "reference rays per pixel side")->check(CLI::Range(1, 16));
  app.add_option("--msaa", msaa, "GL samples per pixel (farvoxels and the GL peers)")->check(CLI::Range(1, 16));
  app.add_option("--name", name, "model name in the results (default: the model's file name without its extension)");
  tuning.add(app);
  app.get_option("--cull-backfaces")->description("farvoxels and the GL peers: do not draw triangles facing away (closed models)");
  app.add_option("--ram-cache", ramMb, "RAM cache budget, MB")->check(CLI::Range(1.0, 1e7));
  app.add_option("--gpu-cache", gpuMb, "GPU cache budget, MB")->check(CLI::Range(1.0, 1e7));
  app.add_flag("--no-meshopt", noMeshopt, "skip the meshoptimizer peers");
  app.add_flag("-q,--quiet", quiet, "no progress bar");
  if (const auto status = fv::cli::parse(app, argc, argv, "fv-bench")) return *status;
  std::sort(tolerances.begin(), tolerances.end());
  tolerances.erase(std::unique(tolerances.begin(), tolerances.end()), tolerances.end());  // "1,1": one row
  if (name.empty()) name = fs::path(model).stem().string();

  fs::path stage;  // this run's pictures and results until all are written
  bool committing = false;  // moving them into place: a failure keeps the rest there
  fv::MadeDirectories madeOut;  // --out and its parents this run made (removed again, empty, when it fails)
  std::optional<fv::StopOnSignal> stop;
  try {
    if (!fs::is_directory(forest)) throw fv::errorInFile(forest, "not a forest directory");
    for (std::size_t i = 0; i < paths.size(); ++i) {
      if (paths[i] != "orbit" && !fs::is_regular_file(paths[i])) throw fv::errorInFile(paths[i], "no such camera path");
      // Its rows would come twice under one name, its images and plots over each other:
      // the same file however spelt, or two files of one name (a path's results are
      // named by its file's stem).
      for (std::size_t k = 0; k < i; ++k) {
        std::error_code ec;
        if (paths[k] == paths[i] || (paths[i] != "orbit" && paths[k] != "orbit" && fs::equivalent(paths[k], paths[i], ec)))
          throw fv::errorInFile(paths[i], "is given twice as --camera-path");
        if (pathNameOf(paths[k]) == pathNameOf(paths[i]))
          throw fv::errorInFile(paths[i], "has the name of " + paths[k] + " (\"" + pathNameOf(paths[i]) +
                                              "\"), which names a path's results: rename one");
      }
    }
    // Its directory would be replaced by the next fv-build, results and all, or
    // refused for holding them.
    fv::refuseInsideForest(out, true);

    // The model, for the reference and the peers.
    if (!quiet) std::fprintf(stderr, "fv-bench: loading %s\n", model.c_str());
    fv::MemorySoup soup;
    fv::Stager stager(soup);
    fv::stageInput(model, stager);
    fv::RayCastReference reference(soup.triangles, soup.origin());
    const fv::MeshModel mesh = noMeshopt ? fv::MeshModel{} : fv::weldSoup(soup.triangles, soup.origin());

    const std::unique_ptr<fv::GlContext> gl = fv::makeHeadlessGl(width, height, "fv-bench");
    fv::DriverOptions o;
    o.ramBudgetBytes = static_cast<std::uint64_t>(ramMb * 1048576.0);
    o.renderer.gpuBudgetBytes = static_cast<std::uint64_t>(gpuMb * 1048576.0);
    tuning.apply(o);
    o.renderer.pageContext = gl->sharedContext();
    fv::FrameDriver driver(o, [](const std::string& m) {
      fv::endProgressLine();
      std::fprintf(stderr, "fv-bench: %s\n", m.c_str());
    });
    fv::addForest(driver.scene(), driver.library(), forest);
    fv::propagateTransforms(driver.scene());
    glm::dvec3 lo, hi;
    fv::sceneBounds(driver.scene(), &lo, &hi);
    // A forest of another model would make every figure meaningless.
    const glm::dvec3 mlo = stager.boundsMin(), mhi = stager.boundsMax();
    // The forest's bounds are the staged triangles', on a 21-bit grid (a step is
    // 5e-7 of the extent): another model of the same class and seed differs by 0.35%.
    const double extent = std::max(1e-12, glm::length(hi - lo));
    if (glm::length(mlo - lo) > 1e-4 * extent || glm::length(mhi - hi) > 1e-4 * extent)
      throw fv::Error("the forest " + forest + " was not built from " + model + " (their bounds differ)");
    fv::RenderTarget target(width, height, msaa);
    // Every camera path read and checked before anything is made or removed.
    std::vector<fv::CameraPath> cameraPaths;
    for (const std::string& pathArg : paths)
      cameraPaths.push_back(pathArg == "orbit" ? fv::CameraPath::orbit(lo, hi) : fv::CameraPath::load(pathArg, lo, hi));
    // Only once the inputs are known good: a failed run leaves no empty output behind.
    std::error_code ec;
    if (!madeOut.create(out, ec)) throw fv::errorInFile(out, "cannot create: " + ec.message());  // images/ when they move in
    // From here on a signal stops the run at its next step (before, nothing was written).
    stop.emplace();
    // This run's pictures and results wait in a staging folder until all are
    // written, so that a run that fails or is interrupted leaves the previous run's
    // pictures beside the previous run's results. One left by a killed run is
    // removed first.
    stage = fs::path(out) / ".fv-bench-partial";
    fs::remove_all(stage, ec);
    if (ec) throw fv::errorInFile(stage, "cannot remove an earlier run's: " + ec.message());
    fs::create_directories(stage / "images", ec);
    if (ec) throw fv::errorInFile(stage, "cannot create: " + ec.message());
    const fs::path images = stage / "images";

    const std::size_t T = tolerances.size(), S = static_cast<std::size_t>(samples);
    Progress progress(paths.size() * (S * (3 + T * (noMeshopt ? 1 : 3))) + (noMeshopt ? 0 : paths.size() * T * 2), quiet);
    std::vector<Result> results, limits;
    std::map<std::pair<std::string, double>, ClassSplit> splits;  // (path, tolerance)

    for (std::size_t pi = 0; pi < paths.size(); ++pi) {
      const fv::CameraPath& path = cameraPaths[pi];
      const std::string pathName = pathNameOf(paths[pi]);
      std::vector<fv::View> views;
      for (std::size_t i = 0; i < S; ++i) {
        const double f = S == 1 ? 0.5 : double(i) / double(S - 1);
        views.push_back(path.at(path.keys.front().t + f * path.duration(), width, height));
      }
      std::vector<fv::Image> refs;
      Result rt{pathName, "embree_rt"}, full{pathName, "fullres"};
      for (std::size_t i = 0; i < S; ++i) {
        refs.push_back(reference.render(views[i], fv::Lighting{}, supersample));
        progress.step(pathName + ": reference " + std::to_string(i + 1) + "/" + std::to_string(S));
        if (i == 0) fv::writePng(images / (pathName + "-0-reference.png"), refs.back());
        const double t0 = fv::wallSeconds();
        const fv::Image one = reference.render(views[i], fv::Lighting{}, 1);
        rt.add((fv::wallSeconds() - t0) * 1000.0, double(soup.triangles.size()), fv::compareImages(one, refs[i]));
        progress.step(pathName + ": Embree 1 ray/pixel " + std::to_string(i + 1) + "/" + std::to_string(S));
      }
      driver.options().tolerancePx = 0.0;  // every leaf
      for (std::size_t i = 0; i < S; ++i) {
        double prims = 0;
        const double ms = timedFrame(driver, views[i], target, &prims);
        const fv::Image img = target.readColor();
        full.add(ms, prims, fv::compareImages(img, refs[i]));
        if (i == 0) fv::writePng(images / (pathName + "-0-fullres.png"), img);
        progress.step(pathName + ": full resolution " + std::to_string(i + 1) + "/" + std::to_string(S));
      }
      for (double tol : tolerances) {
        Result fvr{pathName, "farvoxels", tol};
        ClassSplit& split = splits[{pathName, tol}];
        driver.options().tolerancePx = tol;
        for (std::size_t i = 0; i < S; ++i) {
          double prims = 0;
          const double ms = timedFrame(driver, views[i], target, &prims);
          const fv::Image img = target.readColor();
          fvr.add(ms, prims, fv::compareImages(img, refs[i]));
          driver.options().renderer.classColors = true;  // the same cut, untimed
          driver.settle(views[i], target);
          split.add(img, target.readColor(), refs[i]);
          driver.options().renderer.classColors = false;
          if (i == 0) fv::writePng(images / (pathName + "-0-farvoxels-" + tolText(tol, 2) + ".png"), img);
          progress.step(pathName + ": farvoxels " + tolText(tol, 2) + " px " + std::to_string(i + 1) + "/" + std::to_string(S));
        }
        results.push_back(fvr);
        // What a perfect image at this tolerance's resolution scores (report only).
        if (const int k = static_cast<int>(std::lround(tol)); k >= 2) {
          Result lim{pathName, "block_average", tol};
          for (std::size_t i = 0; i < S; ++i) lim.add(0.0, 0.0, fv::compareImages(blockAverage(refs[i], k), refs[i]));
          limits.push_back(lim);
        }
        results.push_back(full), results.back().tolerance = tol;
        results.push_back(rt), results.back().tolerance = tol;
        if (noMeshopt) continue;
        // The peers get the primitives farvoxels used at this tolerance (mean over the frames).
        const std::size_t targetTris = static_cast<std::size_t>(std::max(1.0, fvr.mean(fvr.primitives)));
        for (int m = 0; m < 2; ++m) {
          const fv::Simplifier how = m == 0 ? fv::Simplifier::Simplify : fv::Simplifier::Sloppy;
          const std::string method = m == 0 ? "meshopt_simplify" : "meshopt_sloppy";
          // Simplified, drawn and dropped: targets differ per path and tolerance, and
          // a 10M model's simplifications would otherwise pile up in memory.
          const fv::MeshModel simple = fv::simplifyMesh(mesh, targetTris, how);
          progress.step(pathName + ": " + method + " to " + std::to_string(targetTris) + " triangles");
          fv::GlMeshRenderer peer(simple);
          Result r{pathName, method, tol};
          for (std::size_t i = 0; i < S; ++i) {
            std::vector<double> ms;
            for (int k = 0; k < 3; ++k) ms.push_back(peer.draw(views[i], target, {}, tuning.cullBackFaces));
            const fv::Image img = target.readColor();
            r.add(median3(ms), double(simple.triangles()), fv::compareImages(img, refs[i]));
            if (i == 0) fv::writePng(images / (pathName + "-0-" + method + "-" + tolText(tol, 2) + ".png"), img);
            progress.step(pathName + ": " + method + " " + std::to_string(i + 1) + "/" + std::to_string(S));
          }
          results.push_back(r);
        }
      }
    }
    progress.finish();

    // results.csv
    std::string csv = "model,path,tolerance,method,frames,frame_ms,primitives,psnr,ssim,coverage_error\n";
    for (const Result& r : results)
      csv += csvField(name) + "," + csvField(r.path) + "," + tolText(r.tolerance, 3) + "," + r.method + "," + std::to_string(r.frames) + "," +
             fmt(r.mean(r.ms), 3) + "," + fmt(r.mean(r.primitives), 0) + "," + fmt(r.mean(r.psnr), 3) + "," +
             fmt(r.mean(r.ssim), 5) + "," + fmt(r.mean(r.coverage), 6) + "\n";
    fv::writeFileAtomically(stage / "results.csv", csv);

    // Plots and report, per path.
    const std::vector<std::pair<std::string, glm::vec3>> methods = {{"farvoxels", {0.85f, 0.2f, 0.15f}},
                                                                    {"fullres", {0.2f, 0.2f, 0.2f}},
                                                                    {"meshopt_simplify", {0.15f, 0.45f, 0.85f}},
                                                                    {"meshopt_sloppy", {0.3f, 0.7f, 0.3f}},
                                                                    {"embree_rt", {0.75f, 0.5f, 0.1f}}};
    std::ostringstream md;
    md << "# fv-bench: " << name << "\n\n"
       << "Model `" << model << "` (" << soup.triangles.size() << " triangles), forest `" << forest << "`, " << width << "x"
       << height << ", " << S << " frames sampled per path, reference: Embree " << supersample << "x" << supersample
       << " rays per pixel. Renderer: " << gl->glDescription() << "; farvoxels with " << tuning.splats
       << " splats" << (std::isinf(tuning.computeSplatMaxPx) ? std::string() : " (compute up to " + fmt(tuning.computeSplatMaxPx, 1) + " px voxels)")
       << ", splat scale "
       << fmt(tuning.splatScale, 2) << ", hole filling " << (tuning.noHoleFill ? "off" : "on")
       << (tuning.cullBackFaces ? ", back faces culled (farvoxels and the GL peers)" : ", two-sided") << ", " << msaa
       << " GL sample(s) per pixel. Frame times are warm (cut complete, median of 3).\n"
       << "PSNR, SSIM (luminance) and coverage error are against the reference, averaged over the frames. `fullres` and "
       << "`embree_rt` do not depend on the tolerance (repeated per tolerance); the meshoptimizer peers are the whole "
       << "model simplified to the primitives farvoxels drew at that tolerance.\n\n";
    for (const std::string& pathArg : paths) {
      const std::string pathName = pathArg == "orbit" ? "orbit" : fs::path(pathArg).stem().string();
      std::vector<fv::PlotSeries> byMs, byPrims;
      for (const auto& [m, color] : methods) {
        fv::PlotSeries a{m, color, {}, true}, b{m, color, {}, true};
        for (const Result& r : results) {
          if (r.path != pathName || r.method != m) continue;
          if ((m == "fullres" || m == "embree_rt") && !a.points.empty()) continue;  // once, not per tolerance
          a.points.push_back({r.mean(r.ms), r.mean(r.psnr)});
          b.points.push_back({r.mean(r.primitives), r.mean(r.psnr)});
        }
        if (m == "embree_rt") b.points.clear();  // not a primitive count comparison
        byMs.push_back(a);
        if (!b.points.empty()) byPrims.push_back(b);
      }
      fv::writePng(stage / (pathName + "-psnr-vs-frame-ms.png"),
                   fv::renderPlot({name + ", " + pathName + ": error against frame time", "frame time, ms (log)", "PSNR, dB", true}, byMs));
      fv::writePng(stage / (pathName + "-psnr-vs-primitives.png"),
                   fv::renderPlot({name + ", " + pathName + ": error against primitives", "primitives per frame (log)", "PSNR, dB", true}, byPrims));
      md << "## " << pathName << "\n\n![error against frame time](" << pathName << "-psnr-vs-frame-ms.png)\n"
         << "![error against primitives](" << pathName << "-psnr-vs-primitives.png)\n\n"
         << "| tolerance px | method | frame ms | primitives | PSNR dB | SSIM | coverage error | frame time / Embree 1 ray/px |\n"
         << "| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |\n";
      for (const Result& r : results) {
        if (r.path != pathName) continue;
        double rtMs = 0;
        for (const Result& q : results)
          if (q.path == pathName && q.method == "embree_rt") rtMs = q.mean(q.ms);
        md << "| " << tolText(r.tolerance, 2) << " | " << r.method << " | " << fmt(r.mean(r.ms), 1) << " | "
           << fmt(r.mean(r.primitives), 0) << " | " << fmt(r.mean(r.psnr), 2) << " | " << fmt(r.mean(r.ssim), 4) << " | "
           << fmt(r.mean(r.coverage), 5) << " | " << (rtMs > 0 ? fmt(r.mean(r.ms) / rtMs, 3) : "") << " |\n";
      }
      md << "\n";
      bool any = false;
      for (const Result& r : limits) {
        if (r.path != pathName) continue;
        if (!any)
          md << "Resolution limit: the reference averaged over T x T pixel blocks (T the tolerance, rounded), what an "
             << "image of perfectly shaded T-pixel primitives on the pixel grid would score:";
        md << (any ? "; " : " ") << tolText(r.tolerance, 2) << " px " << fmt(r.mean(r.psnr), 2) << " dB / " << fmt(r.mean(r.ssim), 4);
        any = true;
      }
      if (any) md << ".\n\n";
      md << "Where farvoxels' error comes from (the same frames drawn in class colours): each class's share of the "
         << "pixels / of the squared error, and the PSNR of its pixels alone.\n\n"
         << "| tolerance px |";
      for (const char* c : kClassNames) md << " " << c << " |";
      md << "\n| ---: |";
      for (int k = 0; k < kClasses; ++k) md << " ---: |";
      md << "\n";
      for (const auto& [key, sp] : splits) {
        if (key.first != pathName) continue;
        double px = 0, se = 0;
        for (int k = 0; k < kClasses; ++k) px += sp.pixels[k], se += sp.se[k];
        md << "| " << tolText(key.second, 2) << " |";
        for (int k = 0; k < kClasses; ++k)
          md << " " << fmt(100.0 * sp.pixels[k] / std::max(px, 1.0), 1) << "% / " << fmt(100.0 * sp.se[k] / std::max(se, 1e-30), 1) << "% ("
             << (sp.pixels[k] > 0 ? fmt(10.0 * std::log10(1.0 / std::max(sp.se[k] / sp.pixels[k], 1e-10)), 2) + " dB" : "-") << ") |";
        md << "\n";
      }
      md << "\n";
    }
    fv::writeFileAtomically(stage / "report.md", md.str());
    committing = true;
    commitRun(stage, out);
    stage.clear();
    if (!quiet) std::printf("fv-bench: wrote %s/results.csv, report.md and plots\n", out.c_str());
    return 0;
  } catch (const Interrupted&) {
    std::error_code ec;
    if (!stage.empty()) fs::remove_all(stage, ec);
    madeOut.removeEmpty();  // the run's own, and empty: as if never made
    fv::endProgressLine();
    std::fprintf(stderr, "fv-bench: interrupted; %s is as the previous run left it\n", out.c_str());
    return 130;
  } catch (const std::exception& e) {
    std::error_code ec;
    if (!stage.empty() && !committing) fs::remove_all(stage, ec);
    if (!committing) madeOut.removeEmpty();
    fv::endProgressLine();
    std::fprintf(stderr, "fv-bench: error: %s\n", e.what());
    return 1;
  }
}
