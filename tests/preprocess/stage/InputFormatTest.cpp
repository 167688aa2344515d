#include "../../support/StagedInput.h"
#include "../../support/TestUtil.h"

// Which reader a file goes to, and what every reader does with a broken file.

#include <fv/core/Error.h>
#include <fv/stage/InputFormat.h>

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

namespace {

using fv::test::Staged;
using fv::test::stage;

}  // namespace


TEST(InputFormat, MalformedFilesFailWithOneLine) {
  fv::test::ScratchDir d;
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"empty.obj", ""},
      {"bad.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [ {"},
      {"bad.glb", "glTF\x02\x00\x00\x00garbage"},
      {"bad.off", "OFF\n3 1 0\n0 0\n"},
      {"bad.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n"},
  };
  for (const auto& [name, text] : bad) {
    fv::test::writeFile(d / name, text);
    try {
      const Staged s = stage(d / name);
      // Some importers accept a broken file as an empty scene: then nothing is staged.
      EXPECT_EQ(s.soup.triangles.size(), 0u) << name;
    } catch (const fv::Error& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
      EXPECT_NE(what.find(name), std::string::npos) << what;
    }
  }
}

TEST(InputFormat, DetectsByExtensionAndMagic) {
  fv::test::ScratchDir d;
  EXPECT_EQ(fv::detectInputFormat("x.PLY"), "ply");
  EXPECT_EQ(fv::detectInputFormat("x.Glb"), "glb");
  fv::test::writeFile(d / "noext", "ply\nformat ascii 1.0\nend_header\n");
  EXPECT_EQ(fv::detectInputFormat(d / "noext"), "ply");
  fv::test::writeFile(d / "x.xyz", "1 2 3\n");
  EXPECT_THROW(fv::detectInputFormat(d / "x.xyz"), fv::Error);
}
