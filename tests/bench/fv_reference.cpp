// fv-reference MODEL -o OUT.png [--eye X Y Z --target X Y Z] [--azimuth A --elevation E]
//               [--width W --height H --fov F --supersample S]
// Renders the original triangles with Embree (the ground truth of fv-bench).

#include "../support/RayCastReference.h"

#include <fv/core/AtomicFile.h>
#include <fv/core/CommandLine.h>
#include <fv/core/Error.h>
#include <fv/core/ProcessStats.h>
#include <fv/image/Image.h>
#include <fv/stage/InputFormat.h>

#include <CLI/CLI.hpp>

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
  app.add_option("--width", width)->check(CLI::Range(1, 16384));
  app.add_option("--height", height)->check(CLI::Range(1, 16384));
  app.add_option("--supersample", ss, "rays per pixel side")->check(CLI::Range(1, 16));
  if (const auto status = fv::cli::parse(app, argc, argv, "fv-reference")) return *status;
  try {
    const std::string ext = std::filesystem::path(output).extension().string();
    const bool exr = ext == ".exr";
    if (!exr && ext != ".png")
      throw fv::errorInFile(output, "the output must be a .png or an .exr file");
    fv::checkOutputFile(output);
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
    const fv::Image img = ref.render(view, fv::Lighting{}, ss);
    if (exr) fv::writeExr(output, img);
    else fv::writePng(output, img);
    std::printf("%s: %zu triangles, BVH %.2f s, %.2f M rays/s\n", output.c_str(), soup.triangles.size(), tBuild,
                ref.lastRaysPerSecond() / 1e6);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fv-reference: error: %s\n", e.what());
    return 1;
  }
}
