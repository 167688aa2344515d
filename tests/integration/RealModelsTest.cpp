// Real files as a new user would try them: Debian's assimp-testmodels (installed by
// scripts/install-deps). Good models stage; broken ones fail with fv::Error; nothing
// crashes.

#include <fv/core/Error.h>
#include <fv/stage/InputFormat.h>

#include <gtest/gtest.h>

#include <filesystem>

namespace {
const std::filesystem::path kModels = "/usr/share/assimp/models";

std::size_t stageCount(const std::filesystem::path& p) {
  fv::MemorySoup soup;
  fv::Stager s(soup);
  fv::stageInput(p, s);
  return soup.triangles.size();
}
}  // namespace

TEST(RealModels, KnownGoodModelsStage) {
  if (!std::filesystem::exists(kModels)) GTEST_SKIP() << "assimp-testmodels not installed";
  const std::vector<std::pair<std::string, std::size_t>> good = {
      {"PLY/cube.ply", 12},          {"PLY/cube_binary.ply", 12}, {"PLY/Wuson.ply", 1000},
      {"PLY/float-color.ply", 1},    {"OBJ/box.obj", 12},         {"OBJ/spider.obj", 1000},
      {"OBJ/WusonOBJ.obj", 1000},    {"STL/Spider_binary.stl", 1000}, {"STL/Spider_ascii.stl", 1000},
      {"STL/sphereWithHole.stl", 100}, {"OFF/Wuson.off", 1000},   {"OFF/Cube.off", 12},
      {"glTF2/BoxTextured-glTF/BoxTextured.gltf", 12},
  };
  for (const auto& [rel, atLeast] : good) {
    const auto p = kModels / rel;
    if (!std::filesystem::exists(p)) continue;
    std::size_t n = 0;
    EXPECT_NO_THROW(n = stageCount(p)) << rel;
    EXPECT_GE(n, atLeast) << rel;
  }
}

TEST(RealModels, CorruptCountsFailFast) {
  if (!std::filesystem::exists(kModels)) GTEST_SKIP() << "assimp-testmodels not installed";
  // A header claiming billions of vertices: rejected before Assimp allocates for it.
  EXPECT_THROW(stageCount(kModels / "invalid/OutOfMemory.off"), fv::Error);
  EXPECT_THROW(stageCount(kModels / "PLY/pond.0.ply"), fv::Error);  // 69 bytes short
}

TEST(RealModels, EveryFileOfOurFormatsStagesOrFailsCleanly) {
  if (!std::filesystem::exists(kModels)) GTEST_SKIP() << "assimp-testmodels not installed";
  int tried = 0;
  for (const auto& dir : {"PLY", "OBJ", "STL", "OFF", "glTF2", "invalid"}) {
    if (!std::filesystem::exists(kModels / dir)) continue;
    for (const auto& e : std::filesystem::recursive_directory_iterator(kModels / dir)) {
      if (!e.is_regular_file()) continue;
      std::string fmt;
      try {
        fmt = fv::detectInputFormat(e.path());
      } catch (const fv::Error&) {
        continue;  // not one of ours (textures, .mtl, .bin)
      }
      ++tried;
      try {
        stageCount(e.path());
      } catch (const fv::Error& err) {
        const std::string what = err.what();
        EXPECT_EQ(what.find('\n'), std::string::npos) << what;
      }
    }
  }
  EXPECT_GT(tried, 20);
}
