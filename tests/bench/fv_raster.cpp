// fv-raster FOREST -o OUT.png [--tolerance T | --level L] [--classes] [view options]
// CPU rendering of a forest's cut, for inspecting builds without GL.

#include "../support/ForestRasterizer.h"
#include "../support/RayCastReference.h"

#include <fv/core/AtomicFile.h>
#include <fv/core/CommandLine.h>
#include <fv/core/Error.h>
#include <fv/image/ImageMetrics.h>
#include <fv/stage/InputFormat.h>

#include <fv/core/ProcessStats.h>
#include <fv/format/ForestManifest.h>

#include <CLI/CLI.hpp>

#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"fv-raster: CPU rendering of a forest's cut"};
  std::string forest, output;
  double azimuth = 35, elevation = 25, distance = 1, fov = 50, tolerance = 1;
  int width = 1024, height = 768, level = -1;
  bool classes = false;
  std::string model;
  int supersample = 4;
  std::vector<double> eye, target;
  app.add_option("forest", forest, "the forest (NAME.fvf)")->required();
  app.add_option("-o,--output", output, "output image (.png)")->required();
  CLI::Option* toleranceOpt = app.add_option("--tolerance", tolerance, "pixels (0: every leaf)")->check(fv::cli::nonNegative());
  app.add_option("--level", level, "draw this level instead of a tolerance cut (and leaves above it; -1: the tolerance cut)")
      ->check(CLI::Range(-1, 1 << 20));
  app.add_flag("--classes", classes, "primitive classes: red K2, yellow K1, white triangles");
  int only = -1;
  app.add_option("--only-class", only, "draw only voxels of class 0 (K1a), 1 (K1b) or 2 (K2)")->check(CLI::Range(-1, 2));
  app.add_option("--azimuth", azimuth, "framing view: degrees around +z");
  app.add_option("--elevation", elevation, "framing view: degrees above the horizon");
  app.add_option("--distance", distance, "framing view: distance as a multiple of the framing distance")->check(fv::cli::positive());
  app.add_option("--fov", fov, "vertical field of view, degrees")->check(fv::cli::range(0.5, 179.0));
  app.add_option("--eye", eye, "camera position")->expected(3);
  app.add_option("--target", target, "point looked at")->expected(3);
  app.add_option("--width", width, "image width, pixels")->check(CLI::Range(1, 16384));
  app.add_option("--height", height, "image height, pixels")->check(CLI::Range(1, 16384));
  app.add_option("--compare", model, "also render MODEL with Embree (S x S rays per pixel) and print the image error");
  app.add_option("--supersample", supersample, "reference rays per pixel side")->check(CLI::Range(1, 16));
  if (const auto status = fv::cli::parse(app, argc, argv, "fv-raster")) return *status;
  // One cut or the other: a level's would have the tolerance ignored (-1 is the tolerance cut).
  if (level >= 0 && toleranceOpt->count() > 0) {
    std::fprintf(stderr, "fv-raster: error: --tolerance and --level %d draw two different cuts: give one\n", level);
    return 1;
  }
  try {
    if (std::filesystem::path(output).extension() != ".png") throw fv::errorInFile(output, "the output must be a .png file");
    fv::checkOutputFile(output);
    fv::refuseInsideForest(output);
    const fv::LocalForest f = fv::openLocalForest(forest);
    fv::View v = fv::framingView(f.manifest.boundsMin, f.manifest.boundsMax, azimuth, elevation, width, height, fov, distance);
    if (!eye.empty()) v.eye = {eye[0], eye[1], eye[2]};
    if (!target.empty()) v.target = {target[0], target[1], target[2]};
    if (const std::string bad = v.problem(); !bad.empty()) throw fv::Error("no view: " + bad);
    fv::RasterOptions o;
    o.tolerancePx = tolerance;
    o.level = level;
    o.classColors = classes;
    o.onlyClass = only;
    fv::RasterStats st;
    const double t0 = fv::wallSeconds();
    const fv::Image img = fv::rasterizeForest(f, v, fv::Lighting{}, o, &st);
    if (!st.nodes && st.badNodes) throw fv::errorInFile(forest, "nothing of the cut could be read: " + st.firstBad);
    if (st.badNodes)
      std::fprintf(stderr, "fv-raster: warning: %llu node%s of the cut skipped, damaged (first: %s); fv-info --verify checks the whole forest\n",
                   static_cast<unsigned long long>(st.badNodes), st.badNodes == 1 ? "" : "s", st.firstBad.c_str());
    // The comparison first: a model that does not load leaves an existing picture as it was.
    if (!model.empty()) {
      fv::MemorySoup soup;
      fv::Stager stager(soup);
      fv::stageInput(model, stager);
      fv::RayCastReference ref(soup.triangles, soup.origin());
      const fv::Image truth = ref.render(v, fv::Lighting{}, supersample);
      const fv::ImageError e = fv::compareImages(img, truth);
      std::printf("vs %s: PSNR %.2f dB, SSIM %.4f, coverage error %.4f\n", model.c_str(), e.psnr, e.ssim, e.coverageError);
    }
    fv::writePng(output, img);
    std::printf("%s: %llu nodes, %llu voxels, %llu triangles, %.2f s\n", output.c_str(),
                static_cast<unsigned long long>(st.nodes), static_cast<unsigned long long>(st.voxels),
                static_cast<unsigned long long>(st.triangles), fv::wallSeconds() - t0);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fv-raster: error: %s\n", e.what());
    return 1;
  }
}
