// fv-build INPUT... -o OUT [--stage-only]
// Stages triangle soups (PLY, OBJ, STL, OFF, glTF) and builds a Far Voxels forest.

#include <fv/core/Error.h>
#include <fv/core/ProcessStats.h>
#include <fv/stage/InputFormat.h>
#include <fv/stage/Stager.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>

namespace fs = std::filesystem;

namespace {

// Removes an output directory this run created, if the run fails.
class CreatedDirGuard {
 public:
  explicit CreatedDirGuard(const fs::path& dir) : mDir(dir) {
    std::error_code ec;
    if (!fs::exists(mDir, ec)) {
      fs::create_directories(mDir, ec);
      if (ec) throw fv::errorInFile(mDir.string(), "cannot create directory: " + ec.message());
      mCreated = true;
    } else if (!fs::is_directory(mDir, ec)) {
      throw fv::errorInFile(mDir.string(), "exists and is not a directory");
    }
  }
  ~CreatedDirGuard() {
    if (mCreated && !mKeep) {
      std::error_code ec;
      fs::remove_all(mDir, ec);
    }
  }
  void keep() { mKeep = true; }

 private:
  fs::path mDir;
  bool mCreated = false;
  bool mKeep = false;
};

int stageOnly(const std::vector<std::string>& inputs, const fs::path& outDir) {
  const double t0 = fv::wallSeconds();
  for (const auto& in : inputs) {
    std::error_code ec;
    if (!fs::is_regular_file(in, ec)) throw fv::errorInFile(in, "no such file");
    fv::detectInputFormat(in);  // fail on an unknown format before creating anything
  }
  CreatedDirGuard guard(outDir);
  const fs::path soup = outDir / "soup.fvs";
  fv::SoupWriter writer(soup);
  fv::Stager stager(writer);
  fv::PlyReadOptions ply;
  ply.tempDir = outDir;
  for (const auto& in : inputs) fv::stageInput(in, stager, ply);
  stager.finish();
  nlohmann::json summary = stager.summaryJson();
  summary["soup"] = soup.string();
  summary["soup_bytes"] = fs::file_size(soup);
  summary["seconds"] = fv::wallSeconds() - t0;
  summary["peak_rss_bytes"] = fv::peakRssBytes();
  fv::writeFileAtomically(outDir / "stage.json", summary.dump(2) + "\n");
  guard.keep();
  std::cout << summary.dump(2) << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"fv-build: stage triangle soups and build Far Voxels forests"};
  std::vector<std::string> inputs;
  std::string output;
  bool stage = false;
  app.add_option("inputs", inputs, "input models (.ply .obj .stl .off .gltf .glb)")->required();
  app.add_option("-o,--output", output, "output: NAME.fvf, or a directory with --stage-only")->required();
  app.add_flag("--stage-only", stage, "only stage the inputs into OUT/soup.fvs and print a JSON summary");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (!stage) throw fv::Error("forest construction is not available yet; use --stage-only");
    return stageOnly(inputs, output);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fv-build: error: %s\n", e.what());
    return 1;
  }
}
