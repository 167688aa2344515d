// fv-reference MODEL -o OUT.png [--eye X Y Z --target X Y Z] [--azimuth A --elevation E]
//               [--width W --height H --fov F --supersample S] [--count-visible]
// Renders the original triangles with Embree (the ground truth of fv-bench).

#include "../support/RayCastReference.h"

#include <fv/core/AtomicFile.h>
#include <fv/core/CommandLine.h>
#include <fv/core/Error.h>
#include <fv/core/ProcessStats.h>
#include <fv/format/ForestManifest.h>
#include <fv/image/Image.h>
#include <fv/stage/InputFormat.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"fv-reference: Embree ray-cast ground truth of a model"};
  std::string model, output;
  std::vector<double> eye, target;
  double azimuth = 35.0, elevation = 25.0, fov = 50.0, distance = 1.0;
  int width = 1024, height = 768, ss = 4;
  app.add_option("model", model, "input model (.ply .obj .stl .off .gltf .glb)")->required();
  app.add_option("-o,--output", output, "output image (.png or .exr)")->required();
  app.add_option("--eye", eye, "camera position")->expected(3);
  app.add_option("--target", target, "point looked at")->expected(3);
  app.add_option("--azimuth", azimuth, "framing view: degrees around +z");
  app.add_option("--elevation", elevation, "framing view: degrees above the horizon");
  app.add_option("--distance", distance, "framing view: distance as a multiple of the framing distance")->check(fv::cli::positive());
  app.add_option("--fov", fov, "vertical field of view, degrees")->check(fv::cli::range(0.5, 179.0));
  app.add_option("--width", width, "image width, pixels")->check(CLI::Range(1, 16384));
  app.add_option("--height", height, "image height, pixels")->check(CLI::Range(1, 16384));
  app.add_option("--supersample", ss, "rays per pixel side")->check(CLI::Range(1, 16));
  bool countVisible = false;
  app.add_flag("--count-visible", countVisible, "also print how many of the model's triangles the samples hit");
  if (const auto status = fv::cli::parse(app, argc, argv, "fv-reference")) return *status;
  try {
    const std::string ext = std::filesystem::path(output).extension().string();
    const bool exr = ext == ".exr";
    if (!exr && ext != ".png")
      throw fv::errorInFile(output, "the output must be a .png or an .exr file");
    fv::checkOutputFile(output);
    fv::refuseInsideForest(output);
    fv::MemorySoup soup;
    fv::Stager stager(soup);
    fv::stageInput(model, stager);
    const double t0 = fv::wallSeconds();
    fv::RayCastReference ref(soup.triangles, soup.origin());
    const double tBuild = fv::wallSeconds() - t0;
    fv::View view = fv::framingView(stager.boundsMin(), stager.boundsMax(), azimuth, elevation, width, height, fov, distance);
    if (!eye.empty()) view.eye = {eye[0], eye[1], eye[2]};
    if (!target.empty()) view.target = {target[0], target[1], target[2]};
    if (const std::string bad = view.problem(); !bad.empty()) throw fv::Error("no view: " + bad);
    fv::RayCastReference::Visible visible;
    const fv::Image img = ref.render(view, fv::Lighting{}, ss, countVisible ? &visible : nullptr);
    if (exr) fv::writeExr(output, img);
    else fv::writePng(output, img);
    std::printf("%s: %zu triangles, BVH %.2f s, %.2f M rays/s\n", output.c_str(), soup.triangles.size(), tBuild,
                ref.lastRaysPerSecond() / 1e6);
    if (countVisible) {
      const std::uint64_t n = visible.triangles(), samples = std::uint64_t(width) * height * ss * ss;
      std::printf("visible: %llu of %zu triangles (%.2f%%) hit by %llu samples; %llu samples (%.1f%%) hit the model\n",
                  static_cast<unsigned long long>(n), soup.triangles.size(),
                  100.0 * double(n) / double(std::max<std::size_t>(soup.triangles.size(), 1)),
                  static_cast<unsigned long long>(samples), static_cast<unsigned long long>(visible.coveredSamples),
                  100.0 * double(visible.coveredSamples) / double(samples));
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fv-reference: error: %s\n", e.what());
    return 1;
  }
}
