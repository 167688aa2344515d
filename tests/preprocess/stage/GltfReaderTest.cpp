#include "../../support/StagedInput.h"
#include "../../support/TestUtil.h"

#include <fv/core/Error.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>
#include <fv/image/Image.h>
#include <fv/stage/AssimpReader.h>
#include <fv/stage/GltfReader.h>

#include <gtest/gtest.h>
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace {

using fv::test::base64;
using fv::test::Staged;
using fv::test::stage;

Staged ours(const std::filesystem::path& p) {
  return fv::test::stageWith(p.string(), "gltf", [&](fv::Stager& s) { fv::readGltf(p, s); });
}
Staged theirs(const std::filesystem::path& p) {
  return fv::test::stageWith(p.string(), "gltf", [&](fv::Stager& s) { fv::readWithAssimp(p, s); });
}
Staged fromText(const std::string& gltf, const std::string& name = "mem.gltf") {
  return fv::test::stageWith(name, "gltf", [&](fv::Stager& s) { fv::readGltfMemory(gltf.data(), gltf.size(), name, s); });
}
std::string errorOf(const std::string& gltf) {
  return fv::test::errorOf([&] { fromText(gltf); });
}

glm::dvec3 world(const Staged& s, const fv::StagedTriangle& t, int k) {
  return s.soup.origin() + glm::dvec3(t.p[k][0], t.p[k][1], t.p[k][2]);
}
using fv::test::faceNormal;

template <class T>
std::string bytesOf(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

// A glTF of one buffer (a data URI of `bin`), the given views, accessors, meshes
// and nodes, its scene the first node.
std::string gltfWith(const std::string& bin, const std::string& views, const std::string& accessors, const std::string& meshes,
                     const std::string& nodes = R"([{"mesh": 0}])", const std::string& more = "") {
  return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": )" + nodes +
         R"(, "meshes": )" + meshes + R"(, "buffers": [{"byteLength": )" + std::to_string(bin.size()) +
         R"(, "uri": "data:application/octet-stream;base64,)" + base64(bin) + R"("}], "bufferViews": )" + views +
         R"(, "accessors": )" + accessors + more + "}";
}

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

// Debian's glTF test models (Assimp's), read by both: the same triangles (corner for
// corner; a strip's or fan's may start at another corner), normals and colours,
// except where this reader does better: KHR_texture_transform applied, an index past
// its vertices an error (Assimp dropped that triangle). Where Assimp fails, this one
// stages or fails with one line naming the file.
TEST(GltfReader, ReadsTheTestModelsAsAssimpDoes) {
  const std::filesystem::path models = "/usr/share/assimp/models/glTF2";
  if (!std::filesystem::exists(models)) GTEST_SKIP() << "assimp-testmodels not installed";
  int compared = 0, triangles = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(models)) {
    const std::string ext = e.path().extension().string(), file = e.path().filename().string();
    if (ext != ".gltf" && ext != ".glb") continue;
    std::string mine, assimp;
    Staged a, b;
    try {
      a = ours(e.path());
    } catch (const fv::Error& x) {
      mine = x.what();
    }
    try {
      b = theirs(e.path());
    } catch (const fv::Error& x) {
      assimp = x.what();
    }
    if (!mine.empty()) {
      EXPECT_EQ(mine.find('\n'), std::string::npos) << mine;
      EXPECT_NE(mine.find(e.path().string()), std::string::npos) << mine;
      // Where Assimp read nothing, this one says so (an empty scene is no model).
      EXPECT_TRUE(!assimp.empty() || file == "IndexOutOfRange.gltf" || b.soup.triangles.empty()) << mine;
      continue;
    }
    if (!assimp.empty()) continue;
    ASSERT_EQ(a.soup.triangles.size(), b.soup.triangles.size()) << e.path();
    for (std::size_t i = 0; i < a.soup.triangles.size(); ++i) {
      const auto &ta = a.soup.triangles[i], &tb = b.soup.triangles[i];
      int turn = -1;
      for (int r = 0; r < 3 && turn < 0; ++r) {
        bool same = true;
        for (int k = 0; k < 3; ++k) same &= glm::length(world(a, ta, k) - world(b, tb, (k + r) % 3)) <= 1e-5 * (1.0 + glm::length(world(b, tb, k)));
        if (same) turn = r;
      }
      ASSERT_GE(turn, 0) << e.path() << " triangle " << i;
      for (int k = 0; k < 3; ++k) {
        const int j = (k + turn) % 3;
        ASSERT_GT(glm::dot(fv::octDecode(ta.n[k]), fv::octDecode(tb.n[j])), 0.999f) << e.path() << " triangle " << i;
        if (file != "TextureTransformTest.gltf") {
          ASSERT_EQ(ta.c[k] & 0xFFFFFFu, tb.c[j] & 0xFFFFFFu) << e.path() << " triangle " << i;  // Assimp: VEC3 colours alpha 0
        }
      }
    }
    ++compared;
    triangles += static_cast<int>(a.soup.triangles.size());
  }
  EXPECT_GE(compared, 20);
  EXPECT_GT(triangles, 250000);  // the Draco engine (through Assimp) and its GLB (read here), the clear-coat spheres
}

// KHR_texture_transform: the coordinates are offset, rotated and scaled before the
// texel is taken (Assimp's were taken untransformed, with a warning).
TEST(GltfReader, TextureTransformIsApplied) {
  fv::test::ScratchDir d;
  fv::writePng(d / "t.png", fv::test::fourTexels());  // red top left, green top right, blue bottom left, white
  const std::vector<float> pos = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const auto withTransform = [&](const std::string& transform, float at) {
    const std::vector<float> uv(6, at);  // every corner at (at, at)
    return gltfWith(bytesOf(pos) + bytesOf(uv), R"([{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24}])",
                    R"([{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                        {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}])",
                    R"([{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}]}])", R"([{"mesh": 0}])",
                    R"(, "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": )" +
                        transform + R"(}}}}], "textures": [{"source": 0}], "images": [{"uri": "t.png"}])");
  };
  const auto colourOf = [&](const std::string& transform, float at = 0.25f) {
    const std::string text = withTransform(transform, at);
    const Staged s = fromText(text, (d / "t.gltf").string());
    EXPECT_EQ(s.soup.triangles.size(), 1u);
    return s.soup.triangles.empty() ? 0u : s.soup.triangles[0].c[0];
  };
  EXPECT_EQ(colourOf("{}"), fv::packRgba(255, 0, 0));                              // (0.25, 0.25): top left
  EXPECT_EQ(colourOf(R"({"offset": [0.5, 0]})"), fv::packRgba(0, 255, 0));          // (0.75, 0.25): top right
  EXPECT_EQ(colourOf(R"({"offset": [0, 0.5]})"), fv::packRgba(0, 0, 255));          // (0.25, 0.75): bottom left
  EXPECT_EQ(colourOf(R"({"scale": [3, 3]})"), fv::packRgba(255, 255, 255));         // (0.75, 0.75)
  // A quarter turn counter-clockwise (v down): (0.25, -0.25), repeating to (0.25, 0.75).
  EXPECT_EQ(colourOf(R"({"rotation": 1.5707963267948966})"), fv::packRgba(0, 0, 255));
  // The extension's own example, "only the lower left quadrant": (0.5, 0.5) goes to
  // (0.25, 0.75).
  EXPECT_EQ(colourOf(R"({"offset": [0, 1], "rotation": 1.57079632679, "scale": [0.5, 0.5]})", 0.5f), fv::packRgba(0, 0, 255));
}

// What the specification and KHR_mesh_quantization allow: positions as unsigned
// shorts scaled by their node, colours as normalized bytes, a sparse accessor's
// substitutions, strips and fans (each triangle facing the same way), and a
// primitive without indices.
TEST(GltfReader, QuantizedSparseStripsAndFans) {
  // A unit square's four corners as 0..1000 in 16 bits, the node scaling by 1/1000.
  const std::vector<std::uint16_t> pos = {0, 0, 0, 1000, 0, 0, 0, 1000, 0, 1000, 1000, 0};  // strip order
  const std::vector<std::uint8_t> rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255};
  const std::vector<std::uint8_t> fan = {0, 1, 3, 2};
  const std::vector<std::uint8_t> sparseIndex = {3, 0, 0, 0};  // one substitution, padded
  const std::vector<std::uint16_t> sparseValue = {2000, 2000, 0, 0};
  const std::string bin = bytesOf(pos) + bytesOf(rgb) + bytesOf(fan) + bytesOf(sparseIndex) + bytesOf(sparseValue);
  const std::string views = R"([{"buffer": 0, "byteLength": 24}, {"buffer": 0, "byteOffset": 24, "byteLength": 12},
    {"buffer": 0, "byteOffset": 36, "byteLength": 4}, {"buffer": 0, "byteOffset": 40, "byteLength": 4},
    {"buffer": 0, "byteOffset": 44, "byteLength": 8}])";
  const std::string accessors = R"([{"bufferView": 0, "componentType": 5123, "count": 4, "type": "VEC3"},
    {"bufferView": 1, "componentType": 5121, "normalized": true, "count": 4, "type": "VEC3"},
    {"bufferView": 2, "componentType": 5121, "count": 4, "type": "SCALAR"},
    {"bufferView": 0, "componentType": 5123, "count": 4, "type": "VEC3",
     "sparse": {"count": 1, "indices": {"bufferView": 3, "componentType": 5121}, "values": {"bufferView": 4}}}])";
  const std::string meshes = R"([{"primitives": [{"attributes": {"POSITION": 0, "COLOR_0": 1}, "mode": 5},
    {"attributes": {"POSITION": 0}, "indices": 2, "mode": 6}, {"attributes": {"POSITION": 3}, "mode": 5}]}])";
  const Staged s = fromText(gltfWith(bin, views, accessors, meshes, R"([{"mesh": 0, "scale": [0.001, 0.001, 0.001]}])",
                                     R"(, "extensionsRequired": ["KHR_mesh_quantization"], "extensionsUsed": ["KHR_mesh_quantization"])"));
  ASSERT_EQ(s.soup.triangles.size(), 6u);
  std::set<std::vector<double>> corners;
  for (const auto& t : s.soup.triangles) {
    EXPECT_GT(faceNormal(t).z, 0.999f);
    for (int k = 0; k < 3; ++k) corners.insert({world(s, t, k).x, world(s, t, k).y});
  }
  // The strip's colours: its first corner red, the second green.
  EXPECT_EQ(s.soup.triangles[0].c[0], fv::packRgba(255, 0, 0));
  EXPECT_EQ(s.soup.triangles[0].c[1], fv::packRgba(0, 255, 0));
  EXPECT_EQ(s.soup.triangles[2].c[0], fv::packRgba(255, 255, 255));  // no material, no colour: glTF's white
  // The sparse copy moved the last corner to (2, 2).
  EXPECT_EQ(corners.count({2.0, 2.0}), 1u);
  EXPECT_NEAR(world(s, s.soup.triangles[4], 0).x, 0.0, 1e-9);
  EXPECT_NEAR(world(s, s.soup.triangles[0], 1).x, 1.0, 1e-6);  // 1000 x 0.001 (float positions)
  EXPECT_EQ(s.counts.vertices, 12u);
}

// Malformed files are one line naming the file and what in it is wrong.
TEST(GltfReader, MalformedFilesAreOneLineErrors) {
  const std::vector<float> pos = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::string bin = bytesOf(pos);
  const std::string view = R"([{"buffer": 0, "byteLength": 36}])";
  const std::string prim = R"([{"primitives": [{"attributes": {"POSITION": 0}}]}])";
  const std::string acc = R"([{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}])";
  EXPECT_EQ(errorOf(gltfWith(bin, view, acc, prim)), "");
  std::string future = gltfWith(bin, view, acc, prim);
  future.replace(future.find("\"2.0\""), 5, "\"3.0\"");
  const std::vector<std::pair<std::string, std::string>> bad = {
      {future, "glTF version '3.0' is not read here"},
      {gltfWith(bin, view, R"([{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"}])", prim), "accessor 0: 4 elements"},
      {gltfWith(bin, R"([{"buffer": 0, "byteOffset": 8, "byteLength": 36}])", acc, prim), "buffer view 0 (36 bytes from byte 8) runs past its buffer's 36"},
      {gltfWith(bin, view, acc, R"([{"primitives": [{"attributes": {"POSITION": 1}}]}])"), "refers to accessor 1, the file has 1"},
      {gltfWith(bin, view, acc, R"([{"primitives": [{"attributes": {"NORMAL": 0}}]}])"), "has no POSITION"},
      {gltfWith(bin, view, R"([{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC7"}])", prim), "no type glTF defines"},
      {gltfWith(bin, view, acc, prim, R"([{"mesh": 0, "children": [0]}])"), "node 0 is reached twice"},
      {gltfWith(bin, view, acc, R"([{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}])", R"([{"mesh": 0}])"),
       "refers to accessor 1"},
      {R"({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 100, "uri": "data:application/octet-stream;base64,AAAA"}],
          "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": )" + acc + R"(, "meshes": )" + prim + "}",
       "buffer 0 says 100 bytes, its data holds 3"},
      {R"({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 36, "uri": "nowhere.bin"}], "bufferViews": )" + view +
           R"(, "accessors": )" + acc + R"(, "meshes": )" + prim + "}",
       "cannot open its buffer"},
      {"{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [ {", "its JSON does not parse"},
      {std::string("glTF\x02\x00\x00\x00\x40\x00\x00\x00", 12) + std::string(8, '\0'), "the file has 20: truncated?"},
      // A reference nested 100,000 deep: shown by its kind (dumping it recursed off the stack).
      {gltfWith(bin, view, acc, R"([{"primitives": [{"attributes": {"POSITION": )" + std::string(100000, '[') + std::string(100000, ']') + "}}]}]"),
       "refers to accessor an array, the file has 1"},
      {gltfWith(bin, view, acc, R"([{"primitives": [{"attributes": {"POSITION": ")" + std::string(100000, 'x') + R"("}}]}])"),
       "refers to accessor \"xxxxxxxx"},
      // Zeros without a view, used again and again: counted over the file.
      {gltfWith(bin, view, R"([{"componentType": 5126, "count": 600000, "type": "VEC3"}])",
                R"([{"primitives": [{"attributes": {"POSITION": 0}}, {"attributes": {"POSITION": 0}}]}])"),
       "no buffer view to hold them"},
      {R"({"asset": {"version": "2.0"}})", "no triangle in its scene: not a model"},
      {R"({"asset": {"version": "2.0"}, "nodes": [{"children": [1]}, {"children": [0]}]})", "no root node"},
      {std::string("glTF\x02\x00\x00\x00\x14\x00\x00\x00\x40\x00\x00\x00JSON", 20), "runs past the file's end"},
  };
  for (const auto& [text, expected] : bad) {
    const std::string e = errorOf(text);
    EXPECT_LT(e.size(), 300u) << e.substr(0, 300);
    EXPECT_NE(e.find("mem.gltf"), std::string::npos) << e;
    EXPECT_NE(e.find(expected), std::string::npos) << expected << " | " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  // An index past the vertices: named with the accessor.
  const std::vector<std::uint16_t> idx = {0, 1, 7, 0};
  const std::string e = errorOf(gltfWith(bin + bytesOf(idx), R"([{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}])",
                                         R"([{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                                             {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}])",
                                         R"([{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}])"));
  EXPECT_NE(e.find("accessor 1: index 7 of a primitive with 3 vertices"), std::string::npos) << e;
}

// glTF's baseColorTexture: each corner the texel at its coordinates, times the base
// colour; a texture that does not read is a warning, and the base colour.
TEST(GltfReader, BaseColourTexture) {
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
  const auto rgb = [](std::uint32_t c) { return c & 0xFFFFFFu; };  // (Assimp gave a VEC3 COLOR_0 alpha 0)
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

TEST(GltfReader, NodeTransformMirroringAndBaseColour) {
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

// Assimp recursed over the node hierarchy: 20,000 nested nodes overflowed the main
// thread's 8 MB stack (SIGSEGV); the walk here keeps its own stack.
TEST(GltfReader, ADeeplyNestedGltfReads) {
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

// What old exporters wrote and Assimp read: a name in Latin-1 (not UTF-8, which the
// JSON parser insists on), base64 wrapped in lines; and a buffer of no bytes named
// by thousands of views is opened once.
TEST(GltfReader, LeniencyAssimpHad) {
  const std::vector<float> pos = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  std::string text = gltfWith(bytesOf(pos), R"([{"buffer": 0, "byteLength": 36}])",
                              R"([{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}])",
                              R"([{"primitives": [{"attributes": {"POSITION": 0}}]}])", std::string(R"([{"mesh": 0, "name": "W)") + "\xFC" + R"(rfel"}])");
  EXPECT_EQ(fromText(text).soup.triangles.size(), 1u);
  const std::size_t at = text.find("base64,") + 7;
  text.insert(at + 8, "\\r\\n");  // an escaped line break inside the base64
  EXPECT_EQ(fromText(text).soup.triangles.size(), 1u);
  fv::test::ScratchDir d;
  fv::test::writeFile(d / "zero.bin", "");
  std::string prims;
  for (int i = 0; i < 3000; ++i) prims += std::string(i ? "," : "") + R"({"attributes": {"POSITION": 1}})";
  const std::string many = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
      "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,)" + base64(bytesOf(pos)) + R"("}, {"byteLength": 0, "uri": "zero.bin"}],
      "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 1, "byteLength": 0}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}, {"bufferView": 1, "componentType": 5126, "count": 0, "type": "VEC3"}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}, )" + prims + "]}]}";
  const Staged s = fromText(many, (d / "many.gltf").string());
  EXPECT_EQ(s.soup.triangles.size(), 1u);
}

// glTF 1.0 goes through Assimp, whose assertions abort the process (Debian builds
// it with them on, and 5.2.5 cannot be given a handler): an accessor past its
// buffer view reached one. A child process imports such a file first, so it is a
// one-line error here, and the file as it was still reads.
TEST(GltfReader, AFileThatCrashesAssimpIsAnError) {
  const std::filesystem::path box = "/usr/share/assimp/models/glTF/BoxTextured-glTF";
  if (!std::filesystem::exists(box / "BoxTextured.gltf")) GTEST_SKIP() << "assimp-testmodels not installed";
  fv::test::ScratchDir d;
  for (const auto& e : std::filesystem::directory_iterator(box)) std::filesystem::copy_file(e.path(), d / e.path().filename());
  EXPECT_GT(stage(d / "BoxTextured.gltf").soup.triangles.size(), 0u);
  nlohmann::json g = nlohmann::json::parse(fv::test::readFile(d / "BoxTextured.gltf"));
  for (auto& [id, accessor] : g["accessors"].items()) accessor["count"] = 1000000000;
  fv::test::writeFile(d / "overrun.gltf", g.dump());
  const std::string why = fv::test::errorOf([&] { stage(d / "overrun.gltf"); });
  EXPECT_NE(why.find("overrun.gltf: malformed: Assimp, which reads this format, crashed on it"), std::string::npos) << why;
  EXPECT_EQ(why.find('\n'), std::string::npos) << why;
}
