#include "../../support/StagedInput.h"
#include "../../support/TestUtil.h"

#include <fv/core/Error.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>
#include <fv/image/Image.h>
#include <fv/stage/InputFormat.h>

#include <gtest/gtest.h>
#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include <cstring>

namespace {

using fv::test::Staged;
using fv::test::base64;
using fv::test::stage;

// One triangle, under a node that translates by (10, 0, 0) and mirrors x, in red.
std::string gltfTriangle() {
  const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::uint16_t idx[4] = {0, 1, 2, 0};
  std::string bin(reinterpret_cast<const char*>(pos), 36);
  bin.append(reinterpret_cast<const char*>(idx), 8);
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
"nodes":[{"mesh":0,"translation":[10,0,0],"scale":[-1,1,1]}],
"materials":[{"pbrMetallicRoughness":{"baseColorFactor":[1,0,0,1]}}],
"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"material":0}]}],
"buffers":[{"byteLength":44,"uri":"data:application/octet-stream;base64,)" +
         base64(bin) + R"("}],
"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],
"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}]})";
}

// A triangle with texture coordinates at three texels' centres of a 2x2 texture,
// its base colour half white.
// With `clamp`, its sampler clamps and the coordinates are the texture's corners;
// with `colours`, COLOR_0 is white, grey and red.
std::string gltfTexturedTriangle(const std::string& image, bool clamp = false, bool colours = false) {
  const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const float uv[6] = {0.25f, 0.25f, 0.75f, 0.25f, 0.25f, 0.75f};
  const float corners[6] = {0, 0, 1, 0, 0, 1};
  const float rgb[9] = {1, 1, 1, 0.5f, 0.5f, 0.5f, 1, 0, 0};
  const std::uint16_t idx[4] = {0, 1, 2, 0};
  std::string bin(reinterpret_cast<const char*>(pos), 36);
  bin.append(reinterpret_cast<const char*>(clamp ? corners : uv), 24);
  bin.append(reinterpret_cast<const char*>(rgb), 36);
  bin.append(reinterpret_cast<const char*>(idx), 8);
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
"materials":[{"pbrMetallicRoughness":{"baseColorFactor":[0.5,0.5,0.5,1],"baseColorTexture":{"index":0}}}],
"samplers":[{"wrapS":)" + std::string(clamp ? "33071" : "10497") + R"(,"wrapT":)" + (clamp ? "33071" : "10497") + R"(}],
"textures":[{"source":0,"sampler":0}],"images":[{"uri":")" + image + R"("}],
"meshes":[{"primitives":[{"attributes":{"POSITION":0,"TEXCOORD_0":1)" + (colours ? R"(,"COLOR_0":2)" : "") +
         R"(},"indices":3,"material":0}]}],
"buffers":[{"byteLength":104,"uri":"data:application/octet-stream;base64,)" +
         base64(bin) + R"("}],
"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":24},
{"buffer":0,"byteOffset":60,"byteLength":36},{"buffer":0,"byteOffset":96,"byteLength":6}],
"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
{"bufferView":1,"componentType":5126,"count":3,"type":"VEC2"},
{"bufferView":2,"componentType":5126,"count":3,"type":"VEC3"},
{"bufferView":3,"componentType":5123,"count":3,"type":"SCALAR"}]})";
}

}  // namespace

// glTF's baseColorTexture: each corner the texel at its coordinates, times the base
// colour; a texture that does not read is a warning, and the base colour.
TEST(AssimpReader, GltfBaseColourTexture) {
  fv::test::ScratchDir d;
  const fv::Image tex = fv::test::fourTexels();
  fv::writePng(d / "t.png", tex);
  fv::test::writeFile(d / "t.gltf", gltfTexturedTriangle("t.png"));
  Staged s = stage(d / "t.gltf");
  ASSERT_EQ(s.soup.triangles.size(), 1u);
  const auto& t = s.soup.triangles[0];
  EXPECT_EQ(t.c[0], fv::packRgba(128, 0, 0));  // (0.25, 0.25): glTF's v runs down, the top-left texel
  EXPECT_EQ(t.c[1], fv::packRgba(0, 128, 0));
  EXPECT_EQ(t.c[2], fv::packRgba(0, 0, 128));
  EXPECT_TRUE(s.warnings.empty());
  fv::test::writeFile(d / "lost.gltf", gltfTexturedTriangle("nowhere.png"));
  s = stage(d / "lost.gltf");
  ASSERT_EQ(s.soup.triangles.size(), 1u);
  EXPECT_EQ(s.soup.triangles[0].c[0], fv::packRgba(128, 128, 128));
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].find("nowhere.png"), std::string::npos) << s.warnings[0];
  // Vertex colours multiply the texel; a clamping sampler keeps the corners' texels
  // (repeating, u = 0 blends both edges); a URI's %20 is a blank.
  fv::test::writeFile(d / "c.gltf", gltfTexturedTriangle("t.png", false, true));
  s = stage(d / "c.gltf");
  const auto rgb = [](std::uint32_t c) { return c & 0xFFFFFFu; };  // Assimp gives a VEC3 COLOR_0 alpha 0
  EXPECT_EQ(rgb(s.soup.triangles[0].c[0]), rgb(fv::packRgba(128, 0, 0)));
  EXPECT_EQ(rgb(s.soup.triangles[0].c[1]), rgb(fv::packRgba(0, 64, 0)));
  EXPECT_EQ(rgb(s.soup.triangles[0].c[2]), rgb(fv::packRgba(0, 0, 0)));
  std::filesystem::copy_file(d / "t.png", d / "my t.png");
  fv::test::writeFile(d / "k.gltf", gltfTexturedTriangle("my%20t.png", true));
  s = stage(d / "k.gltf");
  EXPECT_TRUE(s.warnings.empty()) << s.warnings[0];
  EXPECT_EQ(s.soup.triangles[0].c[0], fv::packRgba(128, 0, 0));
  EXPECT_EQ(s.soup.triangles[0].c[1], fv::packRgba(0, 128, 0));
  EXPECT_EQ(s.soup.triangles[0].c[2], fv::packRgba(0, 0, 128));
  // The same box with its texture beside it, in its .glb, and as a data URI: the
  // same colours, and not the untextured white.
  const std::filesystem::path models = "/usr/share/assimp/models/glTF2";
  if (!std::filesystem::exists(models / "BoxTextured-glTF-Binary")) GTEST_SKIP() << "assimp-testmodels not installed";
  const Staged a = stage(models / "BoxTextured-glTF/BoxTextured.gltf"), b = stage(models / "BoxTextured-glTF-Binary/BoxTextured.glb"),
               c = stage(models / "BoxTextured-glTF-Embedded/BoxTextured.gltf");
  ASSERT_EQ(a.soup.triangles.size(), b.soup.triangles.size());
  ASSERT_EQ(a.soup.triangles.size(), c.soup.triangles.size());
  bool textured = false;
  for (std::size_t i = 0; i < a.soup.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(a.soup.triangles[i].c[k], b.soup.triangles[i].c[k]);
      EXPECT_EQ(a.soup.triangles[i].c[k], c.soup.triangles[i].c[k]);
      textured |= a.soup.triangles[i].c[k] != fv::packRgba(255, 255, 255);
    }
  EXPECT_TRUE(textured);
}

TEST(AssimpReader, StlAsciiAndOff) {
  fv::test::ScratchDir d;
  fv::test::writeFile(d / "t.stl",
                      "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n"
                      "endfacet\nendsolid t\n");
  EXPECT_EQ(stage(d / "t.stl").soup.triangles.size(), 1u);
  fv::test::writeFile(d / "t.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n");
  EXPECT_EQ(stage(d / "t.off").soup.triangles.size(), 2u);
}

TEST(AssimpReader, GltfNodeTransformMirroringAndBaseColour) {
  fv::test::ScratchDir d;
  fv::test::writeFile(d / "t.gltf", gltfTriangle());
  const Staged s = stage(d / "t.gltf");
  ASSERT_EQ(s.soup.triangles.size(), 1u);
  const auto& t = s.soup.triangles[0];
  glm::dvec3 lo(1e9), hi(-1e9);
  for (const auto& p : t.p) {
    const glm::dvec3 w = s.soup.origin() + glm::dvec3(p[0], p[1], p[2]);
    lo = glm::min(lo, w);
    hi = glm::max(hi, w);
  }
  EXPECT_EQ(lo, glm::dvec3(9, 0, 0));  // translated, and mirrored in x
  EXPECT_EQ(hi, glm::dvec3(10, 1, 0));
  EXPECT_EQ(t.c[0], fv::packRgba(255, 0, 0));
  // The mirror flips the winding; the reader flips it back so the face still points +z.
  const glm::vec3 a(t.p[0][0], t.p[0][1], t.p[0][2]), b(t.p[1][0], t.p[1][1], t.p[1][2]),
      c(t.p[2][0], t.p[2][1], t.p[2][2]);
  EXPECT_GT(glm::cross(b - a, c - a).z, 0.0f);
  EXPECT_GT(fv::octDecode(t.n[0]).z, 0.99f);
}

// Assimp and the scene walk recurse over the node hierarchy: 20,000 nested nodes
// overflowed the main thread's 8 MB stack (SIGSEGV); imports run on a larger one.
TEST(AssimpReader, ADeeplyNestedGltfImports) {
  fv::test::ScratchDir d;
  constexpr int kDepth = 20000;
  std::string nodes;
  for (int i = 0; i < kDepth; ++i) nodes += "{\"children\": [" + std::to_string(i + 1) + "]},";
  nodes += "{\"mesh\": 0}";
  const float xyz[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::string gltf =
      R"({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,)" +
      base64(std::string(reinterpret_cast<const char*>(xyz), sizeof xyz)) +
      R"("}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126,
      "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes":
      {"POSITION": 0}}]}], "nodes": [)" + nodes + R"(], "scenes": [{"nodes": [0]}], "scene": 0})";
  fv::test::writeFile(d / "deep.gltf", gltf);
  const Staged s = stage(d / "deep.gltf");
  EXPECT_EQ(s.soup.triangles.size(), 1u);
}

TEST(AssimpReader, MalformedFilesFailWithOneLine) {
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

// Assimp clamps an OFF face's index past the end to the last vertex and reads a
// negative one as 0, and staged the wrong triangles without a word: each is an error
// naming the line, as the PLY reader's are.
TEST(AssimpReader, OffFaceIndicesOutOfRangeAreErrorsAtTheirLine) {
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
// (OBJ, read by our own reader, is tested the same way in ObjReaderTest.)
TEST(AssimpReader, MissingNormalsAreSmoothOnlyWithinTheCreaseAngle) {
  fv::test::ScratchDir d;
  // A cube: every staged normal is its face's.
  std::string off = "OFF\n8 12 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n";
  off += "3 0 2 1\n3 0 3 2\n3 4 5 6\n3 4 6 7\n3 0 1 5\n3 0 5 4\n3 1 2 6\n3 1 6 5\n3 2 3 7\n3 2 7 6\n3 3 0 4\n3 3 4 7\n";
  fv::test::writeFile(d / "cube.off", off);
  const Staged cube = stage(d / "cube.off");
  ASSERT_EQ(cube.soup.triangles.size(), 12u);
  for (const auto& t : cube.soup.triangles) {
    const glm::vec3 a(t.p[0][0], t.p[0][1], t.p[0][2]), b(t.p[1][0], t.p[1][1], t.p[1][2]), c(t.p[2][0], t.p[2][1], t.p[2][2]);
    const glm::vec3 face = glm::normalize(glm::cross(b - a, c - a));
    for (int k = 0; k < 3; ++k) EXPECT_GT(glm::dot(fv::octDecode(t.n[k]), face), 0.999f);
  }
  // Two triangles folded by 10 degrees along their shared edge: one normal there.
  fv::test::writeFile(d / "fold.off", "OFF\n4 2 0\n0 0 0\n0 1 0\n-1 0.5 0\n1 0.5 0.1763\n3 0 1 2\n3 1 0 3\n");
  const Staged fold = stage(d / "fold.off");
  ASSERT_EQ(fold.soup.triangles.size(), 2u);
  const auto normalAt = [](const fv::StagedTriangle& t, float y) {
    for (int k = 0; k < 3; ++k)
      if (t.p[k][0] == 0.0f && t.p[k][1] == y) return fv::octDecode(t.n[k]);
    return glm::vec3(0.0f);
  };
  EXPECT_GT(glm::dot(normalAt(fold.soup.triangles[0], 0.0f), normalAt(fold.soup.triangles[1], 0.0f)), 0.9999f);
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
