#include "../../support/StagedInput.h"
#include "../../support/TestUtil.h"

#include <fv/core/Error.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>
#include <fv/stage/AssimpReader.h>
#include <fv/stage/StlReader.h>
#include <fv/stage/Stager.h>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace {

using Read = fv::test::Staged;

template <class F>
Read readWith(F&& reader) {
  return fv::test::stageWith("mem.stl", "stl", reader);
}

Read readMemory(const std::string& stl, const fv::StlReadOptions& o = {}) {
  return readWith([&](fv::Stager& s) { fv::readStlMemory(stl.data(), stl.size(), "mem.stl", s, o); });
}

// Each facet its own normal, as the file has it.
constexpr fv::StlReadOptions kFacetNormals{true};

// Error text of reading `stl`, or "" when it reads fine.
std::string errorOf(const std::string& stl) { return fv::test::errorOf([&] { readMemory(stl); }); }

struct Facet {
  std::array<float, 3> n;
  std::array<std::array<float, 3>, 3> v;
  std::uint16_t attr = 0;
};

void putFloat(std::string& s, float f) {
  char b[4];
  std::memcpy(b, &f, 4);  // the test machine is little-endian, as STL is
  s.append(b, 4);
}

std::string binaryStl(const std::vector<Facet>& facets, std::string header = "binary", std::uint32_t count = ~0u) {
  header.resize(80, ' ');
  std::string s = header;
  const std::uint32_t n = count == ~0u ? static_cast<std::uint32_t>(facets.size()) : count;
  s.append(reinterpret_cast<const char*>(&n), 4);
  for (const Facet& f : facets) {
    for (float x : f.n) putFloat(s, x);
    for (const auto& v : f.v)
      for (float x : v) putFloat(s, x);
    s.push_back(static_cast<char>(f.attr & 0xff));
    s.push_back(static_cast<char>(f.attr >> 8));
  }
  return s;
}

glm::dvec3 world(const Read& r, const fv::StagedTriangle& t, int k) {
  return r.soup.origin() + glm::dvec3(t.p[k][0], t.p[k][1], t.p[k][2]);
}

glm::vec3 normal(const fv::StagedTriangle& t, int k) { return fv::octDecode(t.n[k]); }

using fv::test::faceNormal;

const Facet kUp{{0, 0, 1}, {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}};

}  // namespace

TEST(StlReader, BinaryFacetsNormalsAndVisCamColours) {
  Facet zeroNormal{{0, 0, 0}, {{{0, 0, 5}, {0, 1, 5}, {1, 0, 5}}}, 0x8000 | (31 << 10)};  // red, wound downwards
  Facet green{{0, 2, 0}, {{{0, 0, 1}, {0, 0, 2}, {1, 0, 1}}}, 0x8000 | (31 << 5)};
  const Read r = readMemory(binaryStl({kUp, zeroNormal, green}));
  ASSERT_EQ(r.soup.triangles.size(), 3u);
  EXPECT_EQ(r.counts.vertices, 9u);
  const auto& t = r.soup.triangles;
  EXPECT_EQ(world(r, t[0], 1), glm::dvec3(1, 0, 0));
  EXPECT_EQ(world(r, t[1], 2), glm::dvec3(1, 0, 5));
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(normal(t[0], k).z, 1.0f, 1e-3f);
    EXPECT_NEAR(normal(t[1], k).z, -1.0f, 1e-3f);  // its winding's, the file's was zero
    EXPECT_NEAR(normal(t[2], k).y, 1.0f, 1e-3f);   // the file's, made unit
    EXPECT_EQ(t[0].c[k], fv::kDefaultColor);      // bit 15 clear: no colour of its own
    EXPECT_EQ(t[1].c[k], fv::packRgba(255, 0, 0));
    EXPECT_EQ(t[2].c[k], fv::packRgba(0, 255, 0));
  }
}

TEST(StlReader, ANormalAgainstTheWindingGivesWayToIt) {
  Facet down = kUp;
  down.n = {0, 0, -1};  // the winding faces +z
  Facet tilted = kUp;
  tilted.n = {0, 0.6f, 0.8f};  // 37 degrees off: kept as the file says
  Facet skewed = kUp;
  skewed.n = {0, 0.9f, 0.1f};  // 84 degrees off: not this facet's
  const Read r = readMemory(binaryStl({down, tilted, skewed}), kFacetNormals);
  ASSERT_EQ(r.soup.triangles.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(normal(r.soup.triangles[0], k).z, 1.0f, 1e-3f);
    EXPECT_NEAR(normal(r.soup.triangles[1], k).y, 0.6f, 1e-2f);
    EXPECT_NEAR(normal(r.soup.triangles[2], k).z, 1.0f, 1e-3f);
  }
}

TEST(StlReader, MaterialiseColoursAndABinaryHeaderThatSaysSolid) {
  // Magics: "COLOR=" and RGBA in the header; bit 15 clear is the facet's own colour,
  // red in the low bits, set is the header's.
  std::string header = "COLOR=";
  header += std::string{10, 20, 30, static_cast<char>(255)};
  Facet own = kUp, object = kUp;
  own.attr = 31;  // red
  object.attr = 0x8000 | 31;
  Read r = readMemory(binaryStl({own, object}, header));
  ASSERT_EQ(r.soup.triangles.size(), 2u);
  EXPECT_EQ(r.soup.triangles[0].c[0], fv::packRgba(255, 0, 0));
  EXPECT_EQ(r.soup.triangles[1].c[2], fv::packRgba(10, 20, 30));
  // SolidWorks and others begin binary headers with "solid": the size decides.
  r = readMemory(binaryStl({kUp, kUp}, "solid part exported as binary"));
  EXPECT_EQ(r.soup.triangles.size(), 2u);
}

TEST(StlReader, AsciiSolidsKeywordsPolygonsAndPrecision) {
  // Upper-case keywords, several solids, a quad fanned into two, a two-vertex loop
  // dropped, facets on one line, no endsolid at the end.
  const std::string stl =
      "  SOLID first part\r\n"
      "FACET NORMAL 0 0 +1.0e0\n OUTER LOOP\n  VERTEX 0 0 0\n  VERTEX 1 0 0\n  VERTEX 0 1 0\n ENDLOOP\nENDFACET\n"
      "endsolid first part\n"
      "solid second\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\n"
      "endloop\nendfacet\n"
      "facet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 endloop endfacet\n"
      "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0e-0\nendloop\nendfacet";
  Read r = readMemory(stl);
  ASSERT_EQ(r.soup.triangles.size(), 4u);
  EXPECT_EQ(r.counts.read, 5u);
  EXPECT_EQ(r.counts.dropped[static_cast<int>(fv::DropReason::Degenerate)], 1u);
  EXPECT_EQ(r.counts.vertices, 12u);
  EXPECT_EQ(world(r, r.soup.triangles[2], 2), glm::dvec3(0, 1, 0));  // the quad's second half
  EXPECT_EQ(r.soup.triangles[0].c[0], fv::kDefaultColor);
  // Coordinates at 1e7 whose quarter units survive: read in double, made relative
  // to the first vertex (a float holds 1e7 to a unit).
  r = readMemory("solid far\nfacet normal 0 0 1\nouter loop\nvertex 10000000.25 0 0\nvertex 10000001.5 0 0\n"
                 "vertex 10000000.25 1.25 0\nendloop\nendfacet\nendsolid far\n");
  ASSERT_EQ(r.soup.triangles.size(), 1u);
  EXPECT_EQ(r.soup.origin(), glm::dvec3(10000000.25, 0, 0));
  EXPECT_EQ(r.soup.triangles[0].p[1][0], 1.25f);
  EXPECT_EQ(r.soup.triangles[0].p[2][1], 1.25f);
}

// What Assimp read and files in the wild hold: lone CRs or no line ends at all, a
// byte order mark, NUL and ^Z padding, a name run into "solid", control bytes in a
// name, a second endsolid and a trailer, NaN as MSVC prints it.
TEST(StlReader, AsciiFilesAsTheyAreWritten) {
  const std::string facet = "facet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 vertex 0 1 0 endloop endfacet ";
  const std::string lines = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n";
  std::string cr = "solid cr\n" + lines + "endsolid cr\n";
  std::replace(cr.begin(), cr.end(), '\n', '\r');
  const std::vector<std::string> files = {
      cr,
      "solid one line " + facet + facet + "endsolid one line",
      "\xEF\xBB\xBFsolid bom\n" + lines + "endsolid bom\n",
      "solid padded\n" + lines + "endsolid padded\n" + std::string(3, '\0') + "\x1a",
      "solid padded, no end\n" + lines + std::string(300, '\0'),
      "solidworks part\n" + lines + "endsolid\n",
      "solid \x01\x02 name\n" + lines + "endsolid\n",
      "solid x\n" + lines + "endsolid x\nendsolid x\nwritten by some tool\n",
      "solid facet test\n" + lines + "endsolid facet test\n",
      "solid part endsolid 2\r\n" + lines + "endsolid\r\n",
      "solid msvc\nfacet normal -1.#IND00 1.#QNAN 1.#INF\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
      "endloop\nendfacet\nendsolid\n",
  };
  for (const std::string& f : files) {
    SCOPED_TRACE(f.substr(0, 24));
    const std::string e = errorOf(f);
    ASSERT_EQ(e, "");
    const Read r = readMemory(f);
    EXPECT_EQ(r.soup.triangles.size(), f.find("one line") != std::string::npos ? 2u : 1u);
    EXPECT_NEAR(normal(r.soup.triangles[0], 0).z, 1.0f, 1e-3f);
  }
}

// Solids run together: a second one's name glued to "solid", facets after an
// endsolid with no solid (Assimp dropped both silently).
TEST(StlReader, SolidsRunTogether) {
  const std::string lines = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n";
  EXPECT_EQ(readMemory("solid a\n" + lines + "endsolid a\nsolidB\n" + lines + "endsolid B\n").soup.triangles.size(), 2u);
  EXPECT_EQ(readMemory("solid a\n" + lines + "endsolid a\n" + lines + lines).soup.triangles.size(), 3u);
  // A word like a number's MSVC spelling is still no number.
  const std::string e = errorOf("solid x\nfacet normal 0 0 1\nouter loop\nvertex junk.#INF 0 0\n");
  EXPECT_NE(e.find("expected a number, found 'junk.#INF'"), std::string::npos) << e;
}

TEST(StlReader, NonFiniteVerticesAreDroppedAndDoNotAnchor) {
  Facet bad = kUp;
  bad.v[0][0] = std::numeric_limits<float>::quiet_NaN();
  bad.v[1] = {1000, 0, 0};
  Facet far = kUp;
  for (auto& v : far.v) v[2] += 500;
  const Read r = readMemory(binaryStl({bad, far}));
  // The NaN facet's first finite vertex anchored the origin; the facet is dropped.
  EXPECT_EQ(r.soup.origin(), glm::dvec3(1000, 0, 0));
  ASSERT_EQ(r.soup.triangles.size(), 1u);
  EXPECT_EQ(r.counts.dropped[static_cast<int>(fv::DropReason::NonFinite)], 1u);
  EXPECT_EQ(world(r, r.soup.triangles[0], 0), glm::dvec3(0, 0, 500));
}

TEST(StlReader, MalformedFilesAreOneLineErrors) {
  EXPECT_NE(errorOf("").find("empty file"), std::string::npos);
  std::string e = errorOf(binaryStl({kUp, kUp}, "x", 3));
  EXPECT_NE(e.find("counts 3 triangles (234 bytes), the file has 184: truncated?"), std::string::npos) << e;
  EXPECT_NE(e.find("80"), std::string::npos) << e;
  e = errorOf(binaryStl({}, "x", 0));
  EXPECT_NE(e.find("counts 0 triangles: not a model"), std::string::npos) << e;
  // Only an exact size says binary (any file of 84 bytes has some count there: an
  // executable's is 64), as for Assimp.
  e = errorOf(binaryStl({kUp, kUp}, "x", 1));
  EXPECT_NE(e.find("counts 1 triangle (134 bytes), the file has 184: not an STL file, or a wrong count"), std::string::npos) << e;
  std::string elf = "\x7f" "ELF\x02\x01\x01";
  elf.resize(80, '\x01');
  elf += std::string("\x40\0\0\0", 4) + std::string(5000, '\x03');
  e = errorOf(elf);
  EXPECT_NE(e.find("counts 64 triangles"), std::string::npos) << e;
  e = errorOf(std::string("\xff\xfes\0o\0l\0i\0d\0", 12));
  EXPECT_NE(e.find("UTF-16 text"), std::string::npos) << e;
  e = errorOf("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 \x01\nendloop\nendfacet\nendsolid\n" + std::string(100, ' '));
  EXPECT_NE(e.find("begins with 'solid', but byte 49 is not text"), std::string::npos) << e;
  e = errorOf("solid x\nfacet normal 0 0 1\nouter loop\nvertex +-1 0 0\n");
  EXPECT_NE(e.find("expected a number, found '+-1'"), std::string::npos) << e;
  e = errorOf(binaryStl({kUp}, "x", 0));
  EXPECT_NE(e.find("counts 0 triangles, but 50 bytes follow"), std::string::npos) << e;
  e = errorOf("hello, this is not a model at all, just some words in a text file that is long enough.\n");
  EXPECT_NE(e.find("not an STL file"), std::string::npos) << e;
  e = errorOf(std::string("\x01\x02\x03", 3));
  EXPECT_NE(e.find("not an STL file"), std::string::npos) << e;
  e = errorOf("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n");
  EXPECT_NE(e.find("line 5"), std::string::npos) << e;
  EXPECT_NE(e.find("ends inside a facet"), std::string::npos) << e;
  e = errorOf("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 zero\n");
  EXPECT_NE(e.find("line 4"), std::string::npos) << e;
  EXPECT_NE(e.find("expected a number, found 'zero'"), std::string::npos) << e;
  e = errorOf("solid x\nfacet normal 0 0 1\nvertex 0 0 0\n");
  EXPECT_NE(e.find("expected 'outer', found 'vertex'"), std::string::npos) << e;
  e = errorOf("solid x\nendsolid x\n");
  EXPECT_NE(e.find("no facet"), std::string::npos) << e;
  e = errorOf("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
              "garbage\n");
  EXPECT_NE(e.find("line 9: expected 'facet' or 'endsolid', found 'garbage'"), std::string::npos) << e;
  for (const std::string& bad : {binaryStl({kUp}, "x", 3), std::string("solid x\nfacet normal 0 0 1\n")})
    EXPECT_EQ(errorOf(bad).find('\n'), std::string::npos);
}

// The files Debian ships with Assimp: the same triangles, normals and colours as
// Assimp read them (which fv-build used for STL before), with facet normals; welded,
// the same triangles, and each corner's normal within 60 degrees of its facet's.
TEST(StlReader, ReadsTheTestModelsAsAssimpDid) {
  const std::filesystem::path models = "/usr/share/assimp/models/STL";
  if (!std::filesystem::exists(models)) GTEST_SKIP() << "assimp-testmodels not installed";
  int compared = 0, opposed = 0;
  for (const char* name : {"Spider_binary.stl", "Spider_ascii.stl", "sphereWithHole.stl", "Wuson.stl", "3DSMaxExport.STL",
                           "triangle_with_two_solids.stl"}) {
    const auto path = models / name;
    if (!std::filesystem::exists(path)) continue;
    const Read ours = readWith([&](fv::Stager& s) { fv::readStl(path, s, kFacetNormals); });
    const Read theirs = readWith([&](fv::Stager& s) { fv::readWithAssimp(path, s); });
    const Read welded = readWith([&](fv::Stager& s) { fv::readStl(path, s); });
    ASSERT_EQ(ours.soup.triangles.size(), theirs.soup.triangles.size()) << name;
    ASSERT_EQ(welded.soup.triangles.size(), ours.soup.triangles.size()) << name;
    ASSERT_GT(ours.soup.triangles.size(), 0u) << name;
    for (std::size_t i = 0; i < ours.soup.triangles.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const auto &a = ours.soup.triangles[i], &b = theirs.soup.triangles[i];
        ASSERT_LT(glm::length(world(ours, a, k) - world(theirs, b, k)), 1e-4) << name << " triangle " << i;
        // Assimp kept a normal against the winding (the spider's all are); ours is the
        // winding's then.
        const glm::vec3 wound = faceNormal(a);
        const glm::vec3 expected = glm::dot(normal(b, k), wound) > 0.0f ? normal(b, k) : wound;
        ASSERT_GT(glm::dot(normal(a, k), expected), 0.999f) << name << " triangle " << i;
        const fv::StagedTriangle& w = welded.soup.triangles[i];
        ASSERT_EQ(std::memcmp(w.p, a.p, sizeof w.p), 0) << name << " triangle " << i;
        ASSERT_GE(glm::dot(normal(w, k), wound), 0.499f) << name << " triangle " << i;
        opposed += glm::dot(normal(b, k), wound) <= 0.0f;
        // Assimp gave STL without colours a white material; ours is the default grey
        // of every format.
        ASSERT_EQ(a.c[k], b.c[k] == fv::packRgba(255, 255, 255) ? fv::kDefaultColor : b.c[k]) << name << " triangle " << i;
      }
    ++compared;
  }
  EXPECT_GE(compared, 4);
  EXPECT_GT(opposed, 1000);  // the spiders' normals
}

namespace {

std::vector<Facet> cylinder(int sides) {
  std::vector<Facet> f;
  for (const auto& t : fv::test::soupCylinder(sides)) f.push_back({{0, 0, 0}, t});
  return f;
}

}  // namespace

// STL shares no vertices: welded by position, a curved surface is lit smooth (each
// corner the surface's normal there, not its facet's), its creases stay sharp, and
// corners at one place on one side of a crease share one normal, so leaves weld.
TEST(StlReader, CornersAtOnePositionAreWeldedForSmoothNormals) {
  constexpr int kSides = 24;  // 15 degrees a facet
  const std::string stl = binaryStl(cylinder(kSides));
  const Read welded = readMemory(stl), flat = readMemory(stl, kFacetNormals);
  ASSERT_EQ(welded.soup.triangles.size(), 4u * kSides);
  ASSERT_EQ(flat.soup.triangles.size(), 4u * kSides);
  // Flat, a corner is 7.5 degrees off the surface; welded, the octahedral encoding's
  // (the caps keep their own: the rims are creases).
  EXPECT_GT(fv::test::worstWallDegrees(flat), 7.0);
  EXPECT_LT(fv::test::worstWallDegrees(welded), 0.5);
  // The same position on the same side: the same normal, bit for bit.
  const auto& t = welded.soup.triangles;
  EXPECT_EQ(t[0].n[0], t[1].n[0]);  // the side's two facets at (1, 0, 0)
  EXPECT_EQ(t[0].n[2], t[1].n[1]);  // and at the next corner up
  EXPECT_NE(t[1].n[1], t[2].n[2]);  // the side's and the cap's there, across the rim
  // ASCII welds as binary does, -0 as 0.
  std::string ascii = "solid c\n";
  for (const Facet& f : cylinder(kSides)) {
    ascii += "facet normal 0 0 0\nouter loop\n";
    for (const auto& v : f.v) {
      ascii += "vertex";
      for (float x : v) {
        ascii += ' ';  // appended apart: GCC 12 warns falsely of " " + std::string(...) here
        ascii += x == 0.0f ? std::string("-0") : std::to_string(x);
      }
      ascii += "\n";
    }
    ascii += "endloop\nendfacet\n";
  }
  const Read fromAscii = readMemory(ascii + "endsolid c\n");
  ASSERT_EQ(fromAscii.soup.triangles.size(), t.size());
  for (std::size_t i = 0; i < t.size(); ++i)
    for (int k = 0; k < 3; ++k) ASSERT_GT(glm::dot(normal(fromAscii.soup.triangles[i], k), normal(t[i], k)), 0.9999f) << i;
}

// Where many faces meet at a point, each side of every crease keeps its own normal:
// a cube's corner (three groups), an octahedron's tip (four), a sheet seen from both
// sides (the same positions wound both ways).
TEST(StlReader, WeldedCreasesStaySharp) {
  std::vector<Facet> f;
  // An octahedron.
  const std::array<std::array<float, 3>, 6> v{{{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}}};
  for (int x : {0, 1})
    for (int y : {2, 3})
      for (int z : {4, 5}) {
        Facet t{{0, 0, 0}, {{v[x], v[y], v[z]}}};
        const glm::vec3 a(v[x][0], v[x][1], v[x][2]), b(v[y][0], v[y][1], v[y][2]), c(v[z][0], v[z][1], v[z][2]);
        if (glm::dot(glm::cross(b - a, c - a), a + b + c) < 0.0f) std::swap(t.v[1], t.v[2]);
        f.push_back(t);
      }
  // A sheet at z = 5, both ways.
  f.push_back({{0, 0, 0}, {{{0, 0, 5}, {1, 0, 5}, {0, 1, 5}}}});
  f.push_back({{0, 0, 0}, {{{0, 0, 5}, {0, 1, 5}, {1, 0, 5}}}});
  const Read r = readMemory(binaryStl(f));
  ASSERT_EQ(r.soup.triangles.size(), f.size());
  for (const auto& t : r.soup.triangles)
    for (int k = 0; k < 3; ++k) EXPECT_GT(glm::dot(normal(t, k), faceNormal(t)), 0.9999f);
}

// Each face is given the average of the faces it was grouped with, whatever their
// order: three faces round a point at 0, 50 and 98 degrees (the middle one within 60
// of both ends, the ends not). Choosing a face's group in the second pass as the
// nearest first face gave the middle one, added to the first group, the third's
// normal in one order.
TEST(StlReader, EachFaceGetsTheNormalOfTheFacesItWasGroupedWith) {
  std::array<Facet, 3> faces;
  const float tilt[3] = {0.0f, 50.0f, 98.0f};
  for (int i = 0; i < 3; ++i) {
    const float t = glm::radians(tilt[i]);
    const std::array<float, 3> e1{1, 0, 0}, e2{0, std::cos(t), -std::sin(t)};  // e1 x e2 = (0, sin t, cos t)
    faces[i] = {{0, 0, 0}, {{{0, 0, 0}, e1, e2}}};
  }
  std::array<int, 3> order = {0, 1, 2};
  do {
    const Read r = readMemory(binaryStl({faces[order[0]], faces[order[1]], faces[order[2]]}));
    ASSERT_EQ(r.soup.triangles.size(), 3u);
    // At the apex (corner 0): faces given one normal are a group, and that normal is
    // their mean (equal weights: each has a right angle there).
    for (const auto& t : r.soup.triangles) {
      glm::vec3 sum(0.0f);
      for (const auto& u : r.soup.triangles)
        if (u.n[0] == t.n[0]) sum += faceNormal(u);
      EXPECT_GT(glm::dot(normal(t, 0), glm::normalize(sum)), 0.9999f) << order[0] << order[1] << order[2];
      EXPECT_GT(glm::dot(normal(t, 0), faceNormal(t)), 0.5f);
    }
  } while (std::next_permutation(order.begin(), order.end()));
}

// A coloured STL's facets each have their own 15-bit colour, a step or two apart
// across a scan's surface: welded, the corners at one position on one side of a
// crease take one colour (their group's first facet's), so its leaves weld as its
// PLY's do. Colours further apart (a CAD model's parts) stay their facets', and with
// facet normals nothing is welded.
TEST(StlReader, WeldedCornersTakeOneColourWhereTheFacetsNearlyAgree) {
  std::vector<Facet> f = cylinder(24);
  for (std::size_t i = 0; i < f.size(); ++i) f[i].attr = static_cast<std::uint16_t>(0x8000 | (20 + i % 2) << 10);  // red 20 or 21 of 31 (VisCAM)
  const Read r = readMemory(binaryStl(f));
  const auto key = [](const fv::StagedTriangle& t, int k) {
    return std::array<float, 3>{t.p[k][0], t.p[k][1], t.p[k][2]};
  };
  std::size_t shared = 0, differing = 0;
  for (const auto& t : r.soup.triangles)
    for (int k = 0; k < 3; ++k)
      for (const auto& u : r.soup.triangles)
        for (int j = 0; j < 3; ++j)
          if (&t != &u && key(t, k) == key(u, j) && t.n[k] == u.n[j]) {
            ++shared;
            differing += t.c[k] != u.c[j];
          }
  EXPECT_GT(shared, 300u);
  EXPECT_EQ(differing, 0u);
  // Read flat, the facets keep their two colours.
  const Read flat = readMemory(binaryStl(f), kFacetNormals);
  std::size_t reds[2] = {0, 0};
  for (const auto& t : flat.soup.triangles) ++reds[t.c[0] == fv::packRgba((21 * 255 + 15) / 31, 0, 0)];
  EXPECT_GT(reds[0], 0u);
  EXPECT_GT(reds[1], 0u);
  // Two coplanar facets sharing an edge, red and green: one normal there, two colours.
  Facet red{{0, 0, 1}, {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}, 0x8000 | (31 << 10)};
  Facet green{{0, 0, 1}, {{{1, 0, 0}, {1, 1, 0}, {0, 1, 0}}}, 0x8000 | (31 << 5)};
  const Read parts = readMemory(binaryStl({red, green}));
  ASSERT_EQ(parts.soup.triangles.size(), 2u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(parts.soup.triangles[0].c[k], fv::packRgba(255, 0, 0));
    EXPECT_EQ(parts.soup.triangles[1].c[k], fv::packRgba(0, 255, 0));
  }
}
