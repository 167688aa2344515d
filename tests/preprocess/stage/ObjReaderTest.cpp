#include "../../support/StagedInput.h"
#include "../../support/TestUtil.h"

#include <fv/core/Error.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>
#include <fv/image/Image.h>
#include <fv/stage/InputFormat.h>
#include <fv/stage/ObjReader.h>
#include <fv/stage/Stager.h>

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include <cmath>
#include <cstring>
#include <string>

namespace {

using fv::test::Staged;
using fv::test::stage;

Staged readMemory(const std::string& obj, const fv::ObjReadOptions& o = {}) {
  return fv::test::stageWith("mem.obj", "obj", [&](fv::Stager& s) { fv::readObjMemory(obj.data(), obj.size(), "mem.obj", s, o); });
}

// Error text of reading `obj`, or "" when it reads fine.
std::string errorOf(const std::string& obj) { return fv::test::errorOf([&] { readMemory(obj); }); }

glm::vec3 position(const fv::StagedTriangle& t, int k) { return {t.p[k][0], t.p[k][1], t.p[k][2]}; }

using fv::test::faceNormal;

const std::string kSquare = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

}  // namespace

TEST(ObjReader, QuadsMaterialAndVertexColours) {
  fv::test::ScratchDir d;
  fv::test::writeFile(d / "m.mtl", "newmtl green\nKd 0 1 0\nnewmtl half red\nKd 1 0 0\n");
  fv::test::writeFile(d / "m.obj", "mtllib m.mtl\n" + kSquare +
                                       "v 0 0 1 0.5 0.5 0.5\nv 1 0 1 255 0 0\nusemtl green\nf 1 2 3 4\n"
                                       "usemtl half red\nf 1 2 5\nusemtl none\nf 1 2 6\nf 1 2 3\n");
  const Staged s = stage(d / "m.obj");
  ASSERT_EQ(s.soup.triangles.size(), 5u);
  EXPECT_EQ(s.soup.triangles[0].c[0], fv::packRgba(0, 255, 0));
  EXPECT_GT(fv::octDecode(s.soup.triangles[0].n[0]).z, 0.99f);  // generated smooth normals
  EXPECT_EQ(s.soup.triangles[2].c[2], fv::packRgba(128, 0, 0));  // grey 0.5 under red
  EXPECT_EQ(s.soup.triangles[3].c[2], fv::packRgba(255, 0, 0));  // a vertex colour in bytes, no material
  EXPECT_EQ(s.soup.triangles[4].c[0], fv::kDefaultColor);
  EXPECT_EQ(s.counts.vertices, 6u);
}

// Faces that meet at more than 60 degrees keep their own normals, gentle ones are
// averaged: a CAD part's edges stay sharp, a scan's surface smooth (as the other
// readers do).
TEST(ObjReader, MissingNormalsAreSmoothOnlyWithinTheCreaseAngle) {
  std::string obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n";
  obj += "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
  const Staged cube = readMemory(obj);
  ASSERT_EQ(cube.soup.triangles.size(), 12u);
  EXPECT_LT(fv::test::worstFaceDegrees(cube), 0.1);
  // Two triangles folded by 10 degrees along their shared edge: one normal there,
  // between the two faces'.
  const Staged fold = readMemory("v 0 0 0\nv 0 1 0\nv -1 0.5 0\nv 1 0.5 0.1763\nf 1 2 3\nf 2 1 4\n");
  ASSERT_EQ(fold.soup.triangles.size(), 2u);
  const glm::vec3 shared = fv::test::cornerNormalAt(fold.soup.triangles[0], 0.0f, 0.0f);
  EXPECT_GT(glm::dot(shared, fv::test::cornerNormalAt(fold.soup.triangles[1], 0.0f, 0.0f)), 0.9999f);
  EXPECT_LT(glm::dot(shared, faceNormal(fold.soup.triangles[0])), 0.9999f);
  EXPECT_GT(glm::dot(shared, faceNormal(fold.soup.triangles[0])), 0.99f);
}

TEST(ObjReader, EveryIndexFormAndGivenNormals) {
  const std::string normals = kSquare + "vt 0 0\nvn 0 0 -1\nvn 1 0 0\n";
  for (const char* face : {"f 1//1 2//1 3//1\n", "f 1/1/1 2/1/1 3/1/1\n", "f -4//-2 -3//-2 -2//-2\n"}) {
    const Staged s = readMemory(normals + face);
    ASSERT_EQ(s.soup.triangles.size(), 1u) << face;
    for (int k = 0; k < 3; ++k) EXPECT_LT(fv::octDecode(s.soup.triangles[0].n[k]).z, -0.999f) << face;
  }
  // Relative indices count back from the last vertex defined before the face.
  const Staged rel = readMemory(kSquare + "f -4 -3 -2\nv 5 5 5\nf -5 -4 -1\n");
  ASSERT_EQ(rel.soup.triangles.size(), 2u);
  EXPECT_EQ(position(rel.soup.triangles[1], 2) - position(rel.soup.triangles[1], 0), glm::vec3(5, 5, 5));
  // Faces with and without normals in one file: the given ones stay, and only the
  // others wait for the second pass.
  const Staged mixed = readMemory(normals + "f 1//2 2//2 3//2\nf 1/1 3/1 4/1\n");
  ASSERT_EQ(mixed.soup.triangles.size(), 2u);
  int given = 0;
  for (const auto& t : mixed.soup.triangles) given += fv::octDecode(t.n[0]).x > 0.999f;
  EXPECT_EQ(given, 1);
  // Comments, blank lines, groups, texture coordinates and a statement continued
  // with a backslash; a polygon is a fan; lines and points are not triangles.
  const Staged rest = readMemory("# c\n\no a\ng b\ns 1\nv 0 0 0 # here\nv 1 0 0\nv 1 1 \\\n 0\nv 0 1 0\n"
                                 "f 1 2 \\\n 3 4\nl 1 2\np 1\nf 1 2\n");
  EXPECT_EQ(rest.soup.triangles.size(), 2u);
  // The line's segment, the point and the two-corner face.
  EXPECT_EQ(rest.counts.dropped[static_cast<int>(fv::DropReason::Degenerate)], 3u);
  // Old Mac line ends (a lone CR), '+' indices and "v x y z w" (divided by w).
  const Staged cr = readMemory("# exported\rv 0 0 0\rv 2 0 0 2\rv 0 1 0\rf +1 +2 +3\r");
  ASSERT_EQ(cr.soup.triangles.size(), 1u);
  EXPECT_EQ(position(cr.soup.triangles[0], 1) - position(cr.soup.triangles[0], 0), glm::vec3(1, 0, 0));
  // An unused first vertex far away takes no precision from those the faces use.
  const Staged far = readMemory("v 1e9 0 0\nv 0 0 0\nv 1e-3 0 0\nv 0 1e-3 0\nf 2 3 4\n");
  EXPECT_EQ(far.soup.triangles.size(), 1u);
  // A concave quad (an arrowhead, its reflex corner second: a fan from the first
  // folds over) is split along the diagonal inside it: both halves face +z, and
  // their areas add up to the quad's.
  const Staged arrow = readMemory("v 2 1 0\nv 0 0.5 0\nv -2 1 0\nv 0 0 0\nf 1 2 3 4\n");
  ASSERT_EQ(arrow.soup.triangles.size(), 2u);
  float area = 0.0f;
  for (const auto& t : arrow.soup.triangles) {
    const glm::vec3 n = glm::cross(position(t, 1) - position(t, 0), position(t, 2) - position(t, 0));
    EXPECT_GT(n.z, 0.0f);
    area += 0.5f * n.z;
  }
  EXPECT_FLOAT_EQ(area, 1.0f);
}

TEST(ObjReader, BadInputNamesItsLine) {
  const std::pair<std::string, std::string> cases[] = {
      {kSquare + "f 1 2 5\n", "mem.obj: line 5: a face refers to vertex 5, and 4 are defined before it"},
      {kSquare + "f 1 2 0\n", "line 5: a face refers to vertex 0 (OBJ counts from 1)"},
      {kSquare + "f 1 2 -5\n", "line 5: a face refers to vertex -5"},
      {kSquare + "f 1//1 2 3\n", "line 5: a face refers to normal 1, and 0 are defined before it"},
      {"v 0 0\n", "line 1: a vertex needs x, y and z"},
      {"v 0 0 x\n", "line 1: expected a number, found 'x'"},
      {kSquare + "\nf 1 2 a\n", "line 6: expected a vertex index, found 'a'"},
      {"f 1 2 3\nv 0 0 0\n", "line 1: a face refers to vertex 1, and 0 are defined before it"},
      {"", "mem.obj: byte 0: empty file"},
      {"# only a comment\n", "mem.obj: no face, line or point: not a model"},
      {"v 0 0 0\n\x1f\x8b\x08 \x01\n", "line 2: not an OBJ statement: '\\x1F\\x8B\\x08'"},
      {"v 0 0 0 0\n", "line 1: a vertex with w 0"},
  };
  for (const auto& [obj, mention] : cases) {
    const std::string e = errorOf(obj);
    EXPECT_NE(e.find(mention), std::string::npos) << obj << " -> " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos);
  }
}

// A material that a later mtllib defines colours every face under it, whether the
// face came with normals (emitted in the first pass) or not (in the second); a
// material file that is not a regular file is skipped.
TEST(ObjReader, MaterialsDefinedLaterAndFilesThatAreNot) {
  fv::test::ScratchDir d;
  fv::test::writeFile(d / "b.mtl", "newmtl blue\nKd +0 0 1\n");
  std::filesystem::create_directory(d / "dir.mtl");
  fv::test::writeFile(d / "m.obj", "mtllib dir.mtl\nmtllib missing.mtl\n" + kSquare +
                                       "vn 0 0 1\nusemtl blue\nf 1 2 3\nf 1//1 3//1 4//1\nmtllib b.mtl\n");
  const Staged s = stage(d / "m.obj");
  ASSERT_EQ(s.soup.triangles.size(), 2u);
  for (const auto& t : s.soup.triangles) EXPECT_EQ(t.c[0], fv::packRgba(0, 0, 255));
}

// Every corner of an octahedron (four faces 70 degrees apart at each vertex) and of
// a concave polygon keeps its face's normal, and the polygon is covered once.
TEST(ObjReader, OctahedronAndConcavePolygons) {
  const Staged oct = readMemory("v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n"
                                "f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n");
  ASSERT_EQ(oct.soup.triangles.size(), 8u);
  for (const auto& t : oct.soup.triangles)
    for (int k = 0; k < 3; ++k) EXPECT_GT(glm::dot(fv::octDecode(t.n[k]), faceNormal(t)), 0.999f);
  // An L (area 3) from a corner beside its reflex one, and an E (area 11).
  for (const auto& [obj, expected] : {std::pair<std::string, float>{"v 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nv 0 0 0\nv 2 0 0\n"
                                                                    "f 1 2 3 4 5 6\n", 3.0f},
                                      {"v 0 0 0\nv 3 0 0\nv 3 1 0\nv 1 1 0\nv 1 2 0\nv 3 2 0\nv 3 3 0\nv 1 3 0\nv 1 4 0\n"
                                       "v 3 4 0\nv 3 5 0\nv 0 5 0\nf 4 5 6 7 8 9 10 11 12 1 2 3\n", 11.0f}}) {
    const Staged poly = readMemory(obj);
    float area = 0.0f;
    for (const auto& t : poly.soup.triangles) {
      const glm::vec3 n = glm::cross(position(t, 1) - position(t, 0), position(t, 2) - position(t, 0));
      EXPECT_GT(n.z, 0.0f);
      area += 0.5f * n.z;
    }
    EXPECT_FLOAT_EQ(area, expected);
  }
}

// A group's average can lie far from one of its faces (here the first face and one
// at 59 degrees each side of it, that one ten times larger): that face keeps its own
// normal rather than one 100 degrees off it.
TEST(ObjReader, NoCornerNormalIsFurtherThanTheCreaseAngleFromItsFace) {
  const double t = 59.0 * 3.14159265358979 / 180.0;
  const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 " + std::to_string(10 * std::cos(t)) + " " +
                          std::to_string(10 * std::sin(t)) + "\nv 0 " + std::to_string(std::cos(t)) + " " +
                          std::to_string(-std::sin(t)) + "\nf 1 2 3\nf 1 2 4\nf 1 2 5\n";
  const Staged s = readMemory(obj);
  ASSERT_EQ(s.soup.triangles.size(), 3u);
  for (const auto& tri : s.soup.triangles)
    for (int k = 0; k < 3; ++k) EXPECT_GT(glm::dot(fv::octDecode(tri.n[k]), faceNormal(tri)), 0.5f);
}

// A 100-corner star from an inner corner, a UTF-8 byte order mark, NULs and a DOS ^Z.
TEST(ObjReader, ALargeConcavePolygonAndOddBytes) {
  std::string obj = "\xEF\xBB\xBFv 0 0 0\n", face = "f";
  double expected = 0.0;
  const int n = 100;
  glm::dvec2 p[n];
  for (int i = 0; i < n; ++i) {
    const double r = i % 2 ? 2.0 : 1.0, a = 2.0 * 3.14159265358979 * i / n;
    p[i] = {r * std::cos(a), r * std::sin(a)};
    obj += "v " + std::to_string(p[i].x) + " " + std::to_string(p[i].y) + " 0\n";
    face += ' ';
    face += std::to_string(i + 2);
  }
  for (int i = 0; i < n; ++i) {
    const glm::dvec2 a = glm::dvec2(std::stod(std::to_string(p[i].x)), std::stod(std::to_string(p[i].y)));
    const glm::dvec2 b = glm::dvec2(std::stod(std::to_string(p[(i + 1) % n].x)), std::stod(std::to_string(p[(i + 1) % n].y)));
    expected += 0.5 * (a.x * b.y - b.x * a.y);
  }
  obj += face + "\n";
  obj += std::string("# end\0\n", 7) + "\x1a";
  const Staged s = readMemory(obj);
  ASSERT_EQ(s.soup.triangles.size(), std::size_t(n - 2));
  double area = 0.0;
  for (const auto& tri : s.soup.triangles) {
    const glm::vec3 c = glm::cross(position(tri, 1) - position(tri, 0), position(tri, 2) - position(tri, 0));
    EXPECT_GT(c.z, 0.0f);
    area += 0.5 * c.z;
  }
  EXPECT_NEAR(area, expected, 1e-3);
}

// Tables spilled to a file and grown there read as those in memory.
TEST(ObjReader, SpilledTablesReadTheSame) {
  std::string obj;
  const int n = 60;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) obj += "v " + std::to_string(x) + " " + std::to_string(y) + " " + std::to_string((x * y) % 7) + "\n";
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const int a = y * (n + 1) + x + 1;
      obj += "f " + std::to_string(a) + " " + std::to_string(a + 1) + " " + std::to_string(a + n + 2) + " " +
             std::to_string(a + n + 1) + "\n";
    }
  fv::ObjReadOptions spill;
  spill.spillBytes = 1u << 12;
  spill.facesPerTrim = 100;
  const Staged inMemory = readMemory(obj), spilled = readMemory(obj, spill);
  ASSERT_EQ(inMemory.soup.triangles.size(), 2u * n * n);
  ASSERT_EQ(spilled.soup.triangles.size(), inMemory.soup.triangles.size());
  for (std::size_t i = 0; i < inMemory.soup.triangles.size(); ++i)
    ASSERT_EQ(std::memcmp(&inMemory.soup.triangles[i], &spilled.soup.triangles[i], sizeof(fv::StagedTriangle)), 0) << i;
}

// Photogrammetry scans carry their colour in textures: map_Kd's texel at each
// corner's texture coordinate (bilinear, repeating), times Kd; -s and -o move the
// coordinates; a texture that does not read is a warning, and Kd.
TEST(ObjReader, TexturedMaterialsColourEachCorner) {
  fv::test::ScratchDir d;
  const fv::Image tex = fv::test::fourTexels();
  std::filesystem::create_directories(d / "maps");
  fv::writePng(d / "maps" / "t.png", tex);
  fv::test::writeFile(d / "m.mtl",
                      "newmtl plain\nmap_Kd maps/t.png\n"
                      "newmtl moved\nKd 0.5 0.5 0.5\nmap_Kd -s 1 1 1 -o 0.5 0 0 -bm 1 maps/t.png\n"
                      "newmtl windows\nmap_Kd C:\\Users\\someone\\t.png\n"
                      "newmtl lost\nKd 0 0 1\nmap_Kd nowhere.jpg\n");
  std::filesystem::copy_file(d / "maps" / "t.png", d / "t.png");
  fv::test::writeFile(d / "m.obj", "mtllib m.mtl\n" + kSquare +
                                       "vt 0.25 0.75\nvt 0.75 0.75\nvt 0.75 0.25\nvt 0.25 0.25\n"
                                       "usemtl plain\nf 1/1 2/2 3/3\nf 1/4 3/3 4/4\n"
                                       "usemtl moved\nf 1/1 2/2 3/3\n"
                                       "usemtl windows\nf 1/-1 2/-2 3/-3\n"
                                       "usemtl lost\nf 1/1 2/2 3/3\n"
                                       "usemtl plain\nf 1 2 3\n");
  const Staged s = stage(d / "m.obj");
  ASSERT_EQ(s.soup.triangles.size(), 6u);
  const auto& t = s.soup.triangles;
  const std::uint32_t red = fv::packRgba(255, 0, 0), green = fv::packRgba(0, 255, 0), blue = fv::packRgba(0, 0, 255),
                      white = fv::packRgba(255, 255, 255);
  EXPECT_EQ(t[0].c[0], red);
  EXPECT_EQ(t[0].c[1], green);
  EXPECT_EQ(t[0].c[2], white);
  EXPECT_EQ(t[1].c[0], blue);
  EXPECT_EQ(t[2].c[0], fv::packRgba(0, 128, 0));    // u + 0.5: green, times Kd 0.5
  EXPECT_EQ(t[2].c[1], fv::packRgba(128, 0, 0));    // and round to red
  EXPECT_EQ(t[3].c[0], blue);                      // vt -1 is the 4th; found by its name
  EXPECT_EQ(t[4].c[0], blue);                      // Kd: the texture does not read
  EXPECT_EQ(t[5].c[0], white);                     // no texture coordinate: Kd (white)
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].find("nowhere.jpg"), std::string::npos) << s.warnings[0];
  EXPECT_NE(s.warnings[0].find("its faces take their material's colour"), std::string::npos) << s.warnings[0];
  // Between texel centres: the mean of the two.
  fv::test::writeFile(d / "h.obj", "mtllib m.mtl\n" + kSquare + "vt 0.5 0.75\nusemtl plain\nf 1/1 2/1 3/1\n");
  EXPECT_EQ(stage(d / "h.obj").soup.triangles[0].c[0], fv::packRgba(128, 128, 0));
}

// What textures in the wild do: a header claiming more than the file holds (stb
// would allocate it: a 57-byte BMP of 20000 x 20000 took 2.4 GB; over 1 GB is refused anyway), a FIFO (fopen
// waited for a writer), one file spelt three ways, a material a later mtllib
// defines again, keywords in lower case, a comment after the name, "Kd r".
TEST(ObjReader, TexturesAsTheyComeAreReadOrSaidOnce) {
  fv::test::ScratchDir d;
  std::string bmp = "BM";
  const auto u32 = [&](std::uint32_t v) { bmp.append(reinterpret_cast<const char*>(&v), 4); };
  const auto u16 = [&](std::uint16_t v) { bmp.append(reinterpret_cast<const char*>(&v), 2); };
  u32(57), u16(0), u16(0), u32(54), u32(40), u32(16000), u32(16000), u16(1), u16(24), u32(0), u32(0), u32(0), u32(0), u32(0),
      u32(0);
  bmp += "abc";
  fv::test::writeFile(d / "huge.bmp", bmp);
  const std::string hugeTga = std::string("\0\0\x02", 3) + std::string(9, '\0') + std::string("\x80\x3e\x80\x3e\x18\x20", 6) + "abcdefghijkl";
  fv::test::writeFile(d / "huge.tga", hugeTga);  // uncompressed, 16000 x 16000 in 30 bytes
  ASSERT_EQ(::mkfifo((d / "fifo.png").c_str(), 0600), 0);
  fv::Image red(1, 1, {1, 0, 0, 1});
  fv::writePng(d / "red.png", red);
  std::filesystem::create_directories(d / "sub");
  fv::test::writeFile(d / "m.mtl",
                      "newmtl huge\nmap_Kd huge.bmp\nnewmtl hugetga\nmap_Kd huge.tga\nnewmtl fifo\nmap_Kd fifo.png\n"
                      "newmtl a\nmap_Kd gone.png\nnewmtl b\nmap_Kd ./gone.png\nnewmtl c\nmap_Kd sub/../gone.png\n"
                      "newmtl lower\nkd 0.5\nmap_kd red.png # a comment\n"
                      "newmtl again\nmap_Kd red.png\n");
  fv::test::writeFile(d / "n.mtl", "newmtl again\nKd 0 0 1\n");
  std::string obj = "mtllib m.mtl\n" + kSquare + "vt 0.5 0.5\nvn 0 0 1\n";
  for (const char* m : {"huge", "hugetga", "fifo", "a", "b", "c", "lower"}) obj += std::string("usemtl ") + m + "\nf 1/1/1 2/1/1 3/1/1\n";
  obj += "usemtl again\nf 1/1/1 2/1/1 3/1/1\nf 1/1 2/1 3/1\nmtllib n.mtl\n";
  fv::test::writeFile(d / "m.obj", obj);
  const Staged s = stage(d / "m.obj");
  ASSERT_EQ(s.soup.triangles.size(), 9u);
  ASSERT_EQ(s.warnings.size(), 4u);
  EXPECT_NE(s.warnings[0].find("huge.bmp: its header claims 16000 x 16000 pixels, more than its 57 bytes can hold"),
            std::string::npos) << s.warnings[0];
  EXPECT_NE(s.warnings[1].find("huge.tga: its header claims 16000 x 16000 pixels, more than its 30 bytes can hold"),
            std::string::npos) << s.warnings[1];
  EXPECT_NE(s.warnings[2].find("fifo.png: cannot open: not a regular file"), std::string::npos) << s.warnings[2];
  EXPECT_NE(s.warnings[3].find("gone.png"), std::string::npos) << s.warnings[3];
  EXPECT_EQ(s.soup.triangles[6].c[0], fv::packRgba(128, 0, 0));  // lower case, Kd 0.5 for all three, the comment cut
  // "again" as defined when its faces came, in both passes (the second face waits
  // for its normals): red, not red x blue.
  EXPECT_EQ(s.soup.triangles[7].c[0], fv::packRgba(255, 0, 0));
  EXPECT_EQ(s.soup.triangles[8].c[0], fv::packRgba(255, 0, 0));
  // -clamp on: a corner at u = 0 is the first column's texel, not the blend of
  // both edges; an RLE TGA far smaller than its pixels reads (only uncompressed
  // formats must hold their pixels).
  fv::writePng(d / "four.png", fv::test::fourTexels());
  std::string tga = std::string("\0\0\x0a", 3) + std::string(9, '\0');
  tga += std::string("\0\x02\0\x02\x18\x20", 6);  // 512 x 512, 24 bits, top-left first
  for (int i = 0; i < 512 * 512 / 128; ++i) tga += std::string("\xff\x00\x80\x00", 4);  // 128 pixels of (0, 128, 0)
  fv::test::writeFile(d / "flat.tga", tga);
  fv::test::writeFile(d / "c.mtl", "newmtl clamp\nmap_Kd -clamp on four.png\nnewmtl tga\nmap_Kd flat.tga\n");
  fv::test::writeFile(d / "c.obj", "mtllib c.mtl\n" + kSquare + "vt 0 1\nvt 1 1\nvt 0 0\n"
                                   "usemtl clamp\nf 1/1 2/2 3/3\nusemtl tga\nf 1/1 2/2 3/3\n");
  const Staged c = stage(d / "c.obj");
  ASSERT_EQ(c.soup.triangles.size(), 2u);
  EXPECT_TRUE(c.warnings.empty()) << c.warnings[0];
  EXPECT_EQ(c.soup.triangles[0].c[0], fv::packRgba(255, 0, 0));
  EXPECT_EQ(c.soup.triangles[0].c[1], fv::packRgba(0, 255, 0));
  EXPECT_EQ(c.soup.triangles[0].c[2], fv::packRgba(0, 0, 255));
  EXPECT_EQ(c.soup.triangles[1].c[0], fv::packRgba(0, 128, 0));
  // Past twenty warnings, a count.
  std::string many = "newmtl m\n", faces = kSquare + "vt 0 0\n";
  for (int i = 0; i < 25; ++i) {
    many += "newmtl t" + std::to_string(i) + "\nmap_Kd missing" + std::to_string(i) + ".png\n";
    faces += "usemtl t" + std::to_string(i) + "\nf 1/1 2/1 3/1\n";
  }
  fv::test::writeFile(d / "many.mtl", many);
  fv::test::writeFile(d / "many.obj", "mtllib many.mtl\n" + faces);
  const Staged m = stage(d / "many.obj");
  ASSERT_EQ(m.warnings.size(), 21u);
  EXPECT_EQ(m.warnings.back(), "5 more warnings like these");
}

// A soup without normals (each face its own vertices: four corners in five at a
// vertex no other such face uses) is welded by position for them, as STL, PLY and
// OFF soups are; a face with `vn`s among it keeps its own.
TEST(ObjReader, ASoupIsWeldedForItsNormals) {
  const auto tris = fv::test::soupCylinder(24);
  std::string obj;
  for (const auto& t : tris)
    for (const auto& v : t) obj += "v " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (std::size_t i = 0; i < tris.size(); ++i)
    obj += "f " + std::to_string(3 * i + 1) + " " + std::to_string(3 * i + 2) + " " + std::to_string(3 * i + 3) + "\n";
  obj += "vn 1 0 0\nv 5 0 0\nv 6 0 0\nv 5 1 0\nf -3//1 -2//1 -1//1\n";  // a face with its own normals
  const Staged r = readMemory(obj);
  ASSERT_EQ(r.soup.triangles.size(), tris.size() + 1);
  // The face with normals comes first (it waits for no second pass), then the soup.
  Staged cylinder = r;
  cylinder.soup.triangles.erase(cylinder.soup.triangles.begin());
  EXPECT_LT(fv::test::worstWallDegrees(cylinder), 0.5);  // by index: flat, 7.5 degrees off
  for (int k = 0; k < 3; ++k) EXPECT_GT(fv::octDecode(r.soup.triangles.front().n[k]).x, 0.999f);
  // A texture that does not read is still said, though first tried in the pass
  // that only gathers the soup's normals.
  fv::test::ScratchDir d;
  fv::test::writeFile(d / "m.mtl", "newmtl t\nmap_Kd nowhere.png\n");
  std::string textured = "mtllib m.mtl\nusemtl t\nvt 0.5 0.5\n";
  for (const auto& t : tris)
    for (const auto& v : t) textured += "v " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (std::size_t i = 0; i < tris.size(); ++i)
    textured += "f " + std::to_string(3 * i + 1) + "/1 " + std::to_string(3 * i + 2) + "/1 " + std::to_string(3 * i + 3) + "/1\n";
  fv::test::writeFile(d / "m.obj", textured);
  const Staged t = fv::test::stage(d / "m.obj");
  EXPECT_LT(fv::test::worstWallDegrees(t), 0.5);
  ASSERT_EQ(t.warnings.size(), 1u);
  EXPECT_NE(t.warnings[0].find("nowhere.png"), std::string::npos) << t.warnings[0];
}
