// The OFF reader: Geomview's header variants, colours, polygons, normals where the
// file has none, and errors at their lines; the same triangles Assimp read.

#include "../../support/StagedInput.h"
#include "../../support/TestUtil.h"

#include <fv/core/Error.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>
#include <fv/stage/AssimpReader.h>
#include <fv/stage/OffReader.h>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <string>
#include <utility>
#include <vector>

namespace {

using fv::test::Staged;
using fv::test::stage;

Staged fromText(const std::string& off) {
  return fv::test::stageWith("mem.off", "off", [&](fv::Stager& s) { fv::readOffMemory(off.data(), off.size(), "mem.off", s); });
}

using fv::test::faceNormal;

}  // namespace

// Assimp clamps an OFF face's index past the end to the last vertex and reads a
// negative one as 0, and staged the wrong triangles without a word: each is an error
// naming the line, as the PLY reader's are.
TEST(OffReader, FaceIndicesOutOfRangeAreErrorsAtTheirLine) {
  fv::test::ScratchDir d;
  const std::string head = "OFF\n# a comment\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n";
  for (const auto& [face, mention] : std::vector<std::pair<std::string, std::string>>{
           {"3 0 2 4\n", "line 9: face 1 refers to vertex 4, the file has 4"},
           {"3 0 -2 3\n", "line 9: face 1 refers to vertex -2"},
           {"3 0 2\n", "line 9: face 1: fewer than 3 indices"}}) {
    fv::test::writeFile(d / "t.off", head + face);
    try {
      stage(d / "t.off");
      FAIL() << face;
    } catch (const fv::Error& e) {
      EXPECT_NE(std::string(e.what()).find(mention), std::string::npos) << e.what();
    }
  }
  fv::test::writeFile(d / "t.off", head + "3 0 2 3\n");
  EXPECT_EQ(stage(d / "t.off").soup.triangles.size(), 2u);
}

// Normals for a model without them. Assimp's smooth normals averaged every vertex at
// one position whatever the angle, so a cube came out a rounded blob; now faces that
// meet at more than 60 degrees keep their own normals, and gentle ones are averaged.
// (Assimp read OFF before; OBJ is tested the same way in ObjReaderTest.)
TEST(OffReader, MissingNormalsAreSmoothOnlyWithinTheCreaseAngle) {
  fv::test::ScratchDir d;
  // A cube: every staged normal is its face's.
  std::string off = "OFF\n8 12 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n";
  off += "3 0 2 1\n3 0 3 2\n3 4 5 6\n3 4 6 7\n3 0 1 5\n3 0 5 4\n3 1 2 6\n3 1 6 5\n3 2 3 7\n3 2 7 6\n3 3 0 4\n3 3 4 7\n";
  fv::test::writeFile(d / "cube.off", off);
  const Staged cube = stage(d / "cube.off");
  ASSERT_EQ(cube.soup.triangles.size(), 12u);
  EXPECT_LT(fv::test::worstFaceDegrees(cube), 0.1);
  // Two triangles folded by 10 degrees along their shared edge: one normal there.
  fv::test::writeFile(d / "fold.off", "OFF\n4 2 0\n0 0 0\n0 1 0\n-1 0.5 0\n1 0.5 0.1763\n3 0 1 2\n3 1 0 3\n");
  const Staged fold = stage(d / "fold.off");
  ASSERT_EQ(fold.soup.triangles.size(), 2u);
  EXPECT_GT(glm::dot(fv::test::cornerNormalAt(fold.soup.triangles[0], 0.0f, 0.0f), fv::test::cornerNormalAt(fold.soup.triangles[1], 0.0f, 0.0f)), 0.9999f);
}

// Debian's OFF models: the triangles Assimp read, corner for corner (Wuson's are
// triangles; the cube's quads are split along another diagonal, so only counted).
TEST(OffReader, ReadsTheTestModelsAsAssimpDid) {
  const std::filesystem::path models = "/usr/share/assimp/models/OFF";
  if (!std::filesystem::exists(models / "Wuson.off")) GTEST_SKIP() << "assimp-testmodels not installed";
  EXPECT_EQ(stage(models / "Cube.off").soup.triangles.size(), 12u);
  for (const char* name : {"Wuson.off"}) {
    const Staged a = stage(models / name);
    const Staged b = fv::test::stageWith(name, "off", [&](fv::Stager& s) { fv::readWithAssimp(models / name, s); });
    ASSERT_EQ(a.soup.triangles.size(), b.soup.triangles.size()) << name;
    ASSERT_GT(a.soup.triangles.size(), 0u);
    for (std::size_t i = 0; i < a.soup.triangles.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        for (int c = 0; c < 3; ++c)
          ASSERT_NEAR(a.soup.origin()[c] + a.soup.triangles[i].p[k][c], b.soup.origin()[c] + b.soup.triangles[i].p[k][c], 1e-5) << name << " " << i;
        ASSERT_GT(glm::dot(fv::octDecode(a.soup.triangles[i].n[k]), fv::octDecode(b.soup.triangles[i].n[k])), 0.999f) << name << " " << i;
      }
  }
}

// Geomview's variants: COFF's vertex colours (bytes or from 0 to 1), NOFF's normals,
// 4OFF's homogeneous coordinate, nOFF's dimension, STOFF's texture coordinates
// (skipped), a face's own colour winning over its vertices', the counts on the
// keyword's line, comments, and a concave polygon covered once.
TEST(OffReader, HeaderVariantsColoursAndPolygons) {
  Staged s = fromText("COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0\n0 1 0 0 0 1 1\n3 0 1 2\n");
  ASSERT_EQ(s.soup.triangles.size(), 1u);
  EXPECT_EQ(s.soup.triangles[0].c[0], fv::packRgba(255, 0, 0));
  EXPECT_EQ(s.soup.triangles[0].c[1], fv::packRgba(0, 255, 0));
  EXPECT_EQ(s.soup.triangles[0].c[2], fv::packRgba(0, 0, 255));  // floats: 0 0 1 1
  s = fromText("OFF 3 1 0 # counts on the keyword's line\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 0 255 0\n");
  ASSERT_EQ(s.soup.triangles.size(), 1u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(s.soup.triangles[0].c[k], fv::packRgba(0, 255, 0));
  s = fromText("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 7\n");  // a colour map's index: ignored
  EXPECT_EQ(s.soup.triangles[0].c[0], fv::kDefaultColor);
  s = fromText("NOFF\n3 1 0\n0 0 0 0 0.6 0.8\n1 0 0 0 0.6 0.8\n0 1 0 0 0.6 0.8\n3 0 1 2\n");
  EXPECT_NEAR(fv::octDecode(s.soup.triangles[0].n[1]).y, 0.6f, 1e-3f);
  s = fromText("4OFF\n3 1 0\n0 0 0 1\n2 0 0 2\n0 3 0 3\n3 0 1 2\n");
  EXPECT_FLOAT_EQ(s.soup.triangles[0].p[1][0] - s.soup.triangles[0].p[0][0], 1.0f);
  EXPECT_FLOAT_EQ(s.soup.triangles[0].p[2][1] - s.soup.triangles[0].p[0][1], 1.0f);
  s = fromText("nOFF\n2\n3 1 0\n0 0\n1 0\n0 1\n3 0 1 2\n");
  ASSERT_EQ(s.soup.triangles.size(), 1u);
  EXPECT_EQ(s.soup.triangles[0].p[2][2], 0.0f);
  s = fromText("STCOFF\n3 1 0\n0 0 0 1 0 0 0.5 0.5\n1 0 0 1 0 0 0.5 0.5\n0 1 0 1 0 0 0.5 0.5\n3 0 1 2\n");
  EXPECT_EQ(s.soup.triangles[0].c[0], fv::packRgba(255, 0, 0));
  // ModelNet's glued count, a UTF-8 byte order mark, lines ended by a CR alone, and
  // a float colour a hair over 1 (bytes only beyond 1.5).
  s = fromText("\xEF\xBB\xBFOFF3 1 0\r0 0 0\r1 0 0\r0 1 0\r3 0 1 2 1.0000001 0.5 0.25\r");
  ASSERT_EQ(s.soup.triangles.size(), 1u);
  EXPECT_EQ(s.soup.triangles[0].c[0], fv::packRgba(255, 128, 64));
  EXPECT_EQ(fv::test::errorOf([] { fromText("OFF\r3 1 0\r0 0 0\r1 0 x\r"); }).find("line 4: expected a number, found 'x'") !=
                std::string::npos,
            true);
  // An L: concave, six corners, four triangles all facing +z.
  s = fromText("OFF\n6 1 0\n0 0 0\n2 0 0\n2 1 0\n1 1 0\n1 2 0\n0 2 0\n6 0 1 2 3 4 5\n");
  ASSERT_EQ(s.soup.triangles.size(), 4u);
  for (const auto& t : s.soup.triangles) EXPECT_GT(faceNormal(t).z, 0.999f);
  EXPECT_EQ(s.counts.vertices, 6u);
}

TEST(OffReader, MalformedFilesAreOneLineErrors) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"", "empty file"},
      {"OFF\n", "the file ends before its vertex and face counts"},
      {"XOFF\n3 1 0\n", "no OFF header keyword"},
      {"OFF BINARY\n", "binary OFF is not read"},
      {"OFF\n1000000 1 0\n0 0 0\n", "more than a"},
      {"OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", "line 4: vertex 1 has 2 values, its header asks for 3"},
      {"OFF\n3 1 0\n0 0 0\n1 0 x\n0 1 0\n3 0 1 2\n", "line 4: expected a number, found 'x'"},
      {"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "line 6: the file ends after 1 of 2 faces"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n", "the file ends after 2 of 3 vertices"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2.5\n", "refers to vertex 2.5"},
  };
  for (const auto& [text, expected] : bad) {
    const std::string e = fv::test::errorOf([&] { fromText(text); });
    EXPECT_NE(e.find("mem.off"), std::string::npos) << e;
    EXPECT_NE(e.find(expected), std::string::npos) << expected << " | " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
}

// A soup (its faces share no vertex, as naive marching cubes writes them) has no
// normals by index but the faces' own: where four corners in five are at a vertex no
// other face uses, the corners are welded by position instead, so a cylinder's wall
// is lit smooth and its rims stay sharp.
TEST(OffReader, ASoupIsWeldedForItsNormals) {
  const auto tris = fv::test::soupCylinder(24);  // 15 degrees a facet
  std::string off = "OFF\n" + std::to_string(3 * tris.size()) + " " + std::to_string(tris.size()) + " 0\n";
  off += fv::test::soupVerticesThenFaces(tris);
  const Staged s = fromText(off);
  ASSERT_EQ(s.soup.triangles.size(), tris.size());
  EXPECT_LT(fv::test::worstWallDegrees(s), 0.5);  // flat, a corner was 7.5 degrees off
}
