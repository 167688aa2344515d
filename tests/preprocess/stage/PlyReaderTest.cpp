#include "../../support/PlyFixture.h"
#include "../../support/StagedInput.h"
#include "../../support/TestUtil.h"

#include <fv/core/Error.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>
#include <fv/image/Image.h>
#include <fv/stage/PlyReader.h>
#include <fv/stage/Stager.h>

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cstring>

using fv::test::PlyFixture;

namespace {

using Read = fv::test::Staged;

Read readMemory(const std::string& data, const fv::PlyReadOptions& o = {}) {
  return fv::test::stageWith("mem.ply", "ply", [&](fv::Stager& s) { fv::readPlyMemory(data.data(), data.size(), "mem.ply", s, o); });
}

// Error text of reading `data`, or "" when it reads fine.
std::string errorOf(const std::string& data) { return fv::test::errorOf([&] { readMemory(data); }); }

glm::dvec3 pos(const Read& r, std::size_t t, int k) {
  const auto& p = r.soup.triangles[t].p[k];
  return r.soup.origin() + glm::dvec3(p[0], p[1], p[2]);
}

// A unit cube of 8 shared vertices and no normals, with `unused` vertices no face uses.
std::string plyCube(int unused) {
  std::string c = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(8 + unused) +
                  "\nproperty float x\nproperty float y\nproperty float z\nelement face 12\n"
                  "property list uchar int vertex_indices\nend_header\n";
  c += "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n";
  for (int i = 0; i < unused; ++i) c += "9 9 " + std::to_string(9 + i) + "\n";
  c += "3 0 2 1\n3 0 3 2\n3 4 5 6\n3 4 6 7\n3 0 1 5\n3 0 5 4\n3 1 2 6\n3 1 6 5\n3 2 3 7\n3 2 7 6\n3 3 0 4\n3 3 4 7\n";
  return c;
}

}  // namespace

TEST(PlyReader, AllEncodingsAndLayoutsReadTheSame) {
  const Read ref = readMemory(fv::test::sampleFixture().build());
  ASSERT_EQ(ref.soup.triangles.size(), 3u);  // quad fanned into two, plus one
  for (auto enc : {PlyFixture::Encoding::Ascii, PlyFixture::Encoding::Little, PlyFixture::Encoding::Big})
    for (bool dbl : {false, true})
      for (bool reversed : {false, true})
        for (bool extra : {false, true})
          for (bool floatColors : {false, true}) {
            PlyFixture f = fv::test::sampleFixture();
            f.encoding = enc;
            f.doublePositions = dbl;
            f.reversedProperties = reversed;
            f.extraProperty = extra;
            f.floatColors = floatColors;
            const Read r = readMemory(f.build());
            ASSERT_EQ(r.soup.triangles.size(), 3u);
            for (std::size_t t = 0; t < 3; ++t)
              for (int k = 0; k < 3; ++k) {
                EXPECT_EQ(pos(r, t, k), pos(ref, t, k));
                EXPECT_EQ(r.soup.triangles[t].c[k], ref.soup.triangles[t].c[k]);
                EXPECT_EQ(r.soup.triangles[t].n[k], ref.soup.triangles[t].n[k]);
              }
          }
}

TEST(PlyReader, ColoursAndNormalsArrive) {
  const Read r = readMemory(fv::test::sampleFixture().build());
  EXPECT_EQ(r.soup.triangles[0].c[0], fv::packRgba(255, 0, 0));
  EXPECT_EQ(r.soup.triangles[0].c[1], fv::packRgba(0, 255, 0));
  EXPECT_GT(fv::octDecode(r.soup.triangles[2].n[0]).x, 0.999f);
}

TEST(PlyReader, MissingNormalsAreComputedAreaWeighted) {
  PlyFixture f = fv::test::sampleFixture();
  f.normals = false;
  const Read r = readMemory(f.build());
  ASSERT_EQ(r.soup.triangles.size(), 3u);
  // The square lies in z = 0, wound counter-clockwise seen from +z.
  EXPECT_GT(fv::octDecode(r.soup.triangles[0].n[0]).z, 0.999f);
  EXPECT_GT(std::fabs(fv::octDecode(r.soup.triangles[2].n[0]).x), 0.999f);
}

// By index, too, a mesh's normals are smooth only within the crease angle (as OBJ's
// and OFF's): a CAD part saved without normals keeps its edges. Area-weighted
// over all faces, the cube's corners pointed along its diagonals.
TEST(PlyReader, MissingNormalsAreSmoothOnlyWithinTheCreaseAngle) {
  const Read cube = readMemory(plyCube(0));
  ASSERT_EQ(cube.soup.triangles.size(), 12u);
  EXPECT_LT(fv::test::worstFaceDegrees(cube), 0.1);
  // Two triangles folded by 10 degrees along their shared edge: one normal there.
  const Read fold = readMemory(
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n0 1 0\n-1 0.5 0\n1 0.5 0.1763\n3 0 1 2\n3 1 0 3\n");
  ASSERT_EQ(fold.soup.triangles.size(), 2u);
  EXPECT_GT(glm::dot(fv::test::cornerNormalAt(fold.soup.triangles[0], 0.0f, 0.0f), fv::test::cornerNormalAt(fold.soup.triangles[1], 0.0f, 0.0f)), 0.9999f);
  EXPECT_GT(glm::dot(fv::test::cornerNormalAt(fold.soup.triangles[0], 0.0f, 1.0f), fv::test::cornerNormalAt(fold.soup.triangles[1], 0.0f, 1.0f)), 0.9999f);
}

TEST(PlyReader, MissingColoursGetTheDefault) {
  PlyFixture f = fv::test::sampleFixture();
  f.colors = false;
  const Read r = readMemory(f.build());
  EXPECT_EQ(r.soup.triangles[0].c[0], fv::kDefaultColor);
}

TEST(PlyReader, LargeOffsetKeepsRelativePrecision) {
  PlyFixture f = fv::test::sampleFixture();
  f.doublePositions = true;
  for (auto& v : f.vertices) v.x += 1e7;
  const Read r = readMemory(f.build());
  EXPECT_DOUBLE_EQ(r.soup.origin().x, 1e7);
  EXPECT_EQ(pos(r, 0, 1).x - 1e7, 1.0);  // exact: float relative to a double origin
}

TEST(PlyReader, PolygonsAreFannedAndShortFacesRejected) {
  PlyFixture f = fv::test::sampleFixture();
  f.faces = {{0, 1, 2, 3, 5, 4}, {0, 1}, {2}};
  const Read r = readMemory(f.build());
  EXPECT_EQ(r.soup.triangles.size(), 4u);
  EXPECT_EQ(r.counts.dropped[int(fv::DropReason::Degenerate)], 2u);
  EXPECT_EQ(r.counts.read, 6u);
}

TEST(PlyReader, TriStripsAreDecoded) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
      "element tristrips 1\nproperty list int int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 1 0\n"
      "8 0 1 2 3 -1 1 3 4\n";
  const Read r = readMemory(ply);
  // Strip 0 1 2 3 gives two triangles; after the restart 1 3 4 gives one.
  EXPECT_EQ(r.soup.triangles.size(), 3u);
}

TEST(PlyReader, ElementsBeyondVertexAndFaceAreSkipped) {
  const std::string ply =
      "ply\nformat ascii 1.0\ncomment x\nobj_info y\nelement material 2\nproperty list uchar float vals\n"
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nproperty uchar red\nproperty uchar green\n"
      "property uchar blue\nelement edge 1\nproperty int a\nproperty int b\nend_header\n"
      "2 0.5 0.25\n0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 9 8 7\n0 1\n";
  const Read r = readMemory(ply);
  ASSERT_EQ(r.soup.triangles.size(), 1u);
  EXPECT_EQ(r.soup.triangles[0].c[0], fv::packRgba(9, 8, 7));  // per-face colour wins
}

TEST(PlyReader, EveryTruncationIsACleanError) {
  for (auto enc : {PlyFixture::Encoding::Little, PlyFixture::Encoding::Ascii}) {
    PlyFixture f = fv::test::sampleFixture();
    f.encoding = enc;
    const std::string full = f.build();
    ASSERT_EQ(errorOf(full), "");
    // Every prefix is either an error or (ASCII: only whitespace missing) a full read.
    for (std::size_t n = 0; n < full.size(); ++n) {
      const std::string cut = full.substr(0, n);
      std::string err;
      std::size_t triangles = 0;
      try {
        triangles = readMemory(cut).soup.triangles.size();
      } catch (const fv::Error& e) {
        err = e.what();
      }
      if (err.empty()) {
        EXPECT_EQ(enc, PlyFixture::Encoding::Ascii) << "binary prefix " << n << " read without error";
        EXPECT_EQ(triangles, 3u);
      } else {
        EXPECT_EQ(err.find('\n'), std::string::npos);
        EXPECT_EQ(err.rfind("mem.ply: ", 0), 0u) << err;
      }
    }
  }
}

TEST(PlyReader, CorruptInputsNameThePlace) {
  PlyFixture f = fv::test::sampleFixture();
  f.faces = {{0, 1, 99}};
  EXPECT_NE(errorOf(f.build()).find("refers to vertex 99"), std::string::npos);
  f.faces = {{0, 1, -1}};
  EXPECT_NE(errorOf(f.build()).find("refers to vertex -1"), std::string::npos);

  EXPECT_NE(errorOf("").find("empty file"), std::string::npos);
  EXPECT_NE(errorOf("PLY\n").find("not a PLY file"), std::string::npos);
  EXPECT_NE(errorOf("ply\nformat ascii 1.0\nelement vertex 1\n").find("no end_header"), std::string::npos);
  EXPECT_NE(errorOf("ply\nformat ascii 2.0\nend_header\n").find("unsupported PLY version"), std::string::npos);
  EXPECT_NE(errorOf("ply\nformat ascii 1.0\nproperty float x\nend_header\n").find("property before"), std::string::npos);
  EXPECT_NE(errorOf("ply\nformat ascii 1.0\nelement vertex 1\nproperty quux x\nend_header\n").find("bad property"),
            std::string::npos);
  EXPECT_NE(errorOf("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n")
                .find("lacks x, y or z"),
            std::string::npos);
  const std::string ascii = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                            "property float z\nend_header\n1 2 abc\n";
  EXPECT_NE(errorOf(ascii).find("line 8: expected a number, found 'abc'"), std::string::npos) << errorOf(ascii);
  const std::string facesFirst = "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\n"
                                 "element vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
                                 "3 0 1 2\n0 0 0\n1 0 0\n0 1 0\n";
  EXPECT_NE(errorOf(facesFirst).find("faces before vertices"), std::string::npos);
}

// ASCII records are read as tokens: one may run over lines, a line may hold several.
// But a record that begins mid-line, after another, and runs on to a later line
// shows a header declaring other properties than the lines hold (a value too many
// or too few on a line): read on, that was reported lines later as a face's
// "trailing data", or not at all.
TEST(PlyReader, AnAsciiRecordBeginningMidLineEndsOnItsLine) {
  const std::string header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                             "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  EXPECT_EQ(errorOf(header + "0 0 0\n1 0 0 \t\r\n0 1 0\n3 0 1 2"), "");       // blanks and CR left are fine
  EXPECT_EQ(errorOf(header + "0 0\n0\n1 0\n0\n0 1 0\n3 0\n1 2\n"), "");         // records over lines
  EXPECT_EQ(errorOf(header + "0 0 0 1 0 0\n0 1 0 3 0 1 2\n"), "");               // several on a line
  // A value too many on a line: the next record begins mid-line and runs on.
  const std::string more = errorOf(header + "0 0 0\n1 0 0 7\n0 1 0\n3 0 1 2\n");
  EXPECT_NE(more.find("line 11: vertex 2 begins mid-line, after the record before it, and runs on to line 12: the lines "
                      "do not hold what the header declares for 'vertex'"),
            std::string::npos)
      << more;
  // A property the lines lack.
  const std::string fewer = errorOf("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                    "property float z\nproperty float w\nend_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n");
  EXPECT_NE(fewer.find("line 10: vertex 1 begins mid-line"), std::string::npos) << fewer;
  // The faces' pass that gathers normals and the one that reads them agree.
  const std::string face = errorOf(header + "0 0 0\n1 0 0\n0 1 0 3\n0 1 2\n");
  EXPECT_NE(face.find("line 12: face 0 begins mid-line"), std::string::npos) << face;
  EXPECT_NE(errorOf(header + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2 5\n").find("line 13: trailing data"), std::string::npos);
}

TEST(PlyReader, OversizedCountsAreRejectedBeforeAllocating) {
  PlyFixture f = fv::test::sampleFixture();
  std::string s = f.build();
  const std::string from = "element vertex 7", to = "element vertex 900000000000";
  s.replace(s.find(from), from.size(), to);
  const std::string err = errorOf(s);
  EXPECT_NE(err.find("element counts need at least"), std::string::npos) << err;
  // A face whose vertex count runs past the end of the file.
  PlyFixture g = fv::test::sampleFixture();
  std::string t = g.build();
  const std::size_t faceData = t.size() - (1 + 16 + 1 + 12);
  t[faceData] = static_cast<char>(250);
  EXPECT_NE(errorOf(t), "");
}

TEST(PlyReader, TrailingGarbageIsAnError) {
  for (auto enc : {PlyFixture::Encoding::Little, PlyFixture::Encoding::Ascii}) {
    PlyFixture f = fv::test::sampleFixture();
    f.encoding = enc;
    EXPECT_EQ(errorOf(f.build() + "\n"), "");  // a final newline is fine
    EXPECT_NE(errorOf(f.build() + "garbage").find("trailing data"), std::string::npos);
  }
}

TEST(PlyReader, NonFiniteAndDegenerateTrianglesAreCounted) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\nnan 0 0\n2 0 0\ninf 1 1\n"
      "3 0 1 2\n3 0 1 3\n3 0 0 2\n3 0 1 4\n";
  const Read r = readMemory(ply);
  EXPECT_EQ(r.counts.kept, 1u);
  EXPECT_EQ(r.counts.dropped[int(fv::DropReason::NonFinite)], 1u);
  EXPECT_EQ(r.counts.dropped[int(fv::DropReason::Degenerate)], 1u);
  EXPECT_EQ(r.counts.dropped[int(fv::DropReason::Collinear)], 1u);
}

TEST(PlyReader, LargeVertexTablesSpillToAFileAndSurviveTrimming) {
  // Force the file-backed path and frequent trims with a tiny threshold.
  PlyFixture f = fv::test::sampleFixture();
  for (int i = 0; i < 2000; ++i) {
    const double x = i * 0.01;
    const std::int64_t b = static_cast<std::int64_t>(f.vertices.size());
    f.vertices.push_back({x, 0, 5, 0, 0, 1});
    f.vertices.push_back({x + 0.005, 0, 5, 0, 0, 1});
    f.vertices.push_back({x, 0.005, 5, 0, 0, 1});
    f.faces.push_back({b, b + 1, b + 2});
  }
  fv::PlyReadOptions o;
  o.spillBytes = 1024;
  o.facesPerTrim = 7;
  f.normals = false;  // and the two-pass normal computation, both tables spilled
  const Read spilled = readMemory(f.build(), o);
  const Read plain = readMemory(f.build());
  ASSERT_EQ(spilled.soup.triangles.size(), plain.soup.triangles.size());
  EXPECT_EQ(0, std::memcmp(spilled.soup.triangles.data(), plain.soup.triangles.data(),
                           plain.soup.triangles.size() * sizeof(fv::StagedTriangle)));
}

// Textured scans as MeshLab writes them: "comment TextureFile NAME" (one a
// texnumber, in order), per-corner "texcoord" lists or per-vertex texture_u/v; the
// texel is the corner's colour. A texture that does not read is a warning.
TEST(PlyReader, TextureFilesColourCornersAndVertices) {
  fv::test::ScratchDir d;
  const fv::Image tex = fv::test::fourTexels();
  fv::writePng(d / "a.png", tex);
  fv::Image grey(1, 1, {0.5f, 0.5f, 0.5f, 1});
  fv::writePng(d / "b.png", grey);
  const std::string head = "ply\nformat ascii 1.0\ncomment TextureFile a.png\ncomment TextureFile b.png\n"
                           "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  fv::test::writeFile(d / "wedge.ply", head + "element face 2\nproperty list uchar int vertex_indices\n"
                                              "property list uchar float texcoord\nproperty int texnumber\nend_header\n"
                                              "0 0 0\n1 0 0\n0 1 0\n"
                                              "3 0 1 2 6 0.25 0.75 0.75 0.75 0.25 0.25 0\n"
                                              "3 0 1 2 6 0.25 0.75 0.75 0.75 0.25 0.25 1\n");
  const fv::test::Staged w = fv::test::stage(d / "wedge.ply");
  ASSERT_EQ(w.soup.triangles.size(), 2u);
  EXPECT_EQ(fv::test::cornerColours(w.soup.triangles[0]),
            (fv::test::Corners{fv::packRgba(255, 0, 0), fv::packRgba(0, 255, 0), fv::packRgba(0, 0, 255)}));
  EXPECT_EQ(w.soup.triangles[1].c[1], fv::packRgba(128, 128, 128));  // texnumber 1
  EXPECT_TRUE(w.warnings.empty());
  fv::test::writeFile(d / "vertex.ply", head + "property float texture_u\nproperty float texture_v\n"
                                               "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                               "0 0 0 0.75 0.25\n1 0 0 0.25 0.75\n0 1 0 0.75 0.75\n3 0 1 2\n");
  const fv::test::Staged v = fv::test::stage(d / "vertex.ply");
  ASSERT_EQ(v.soup.triangles.size(), 1u);
  EXPECT_EQ(fv::test::cornerColours(v.soup.triangles[0]),
            (fv::test::Corners{fv::packRgba(255, 255, 255), fv::packRgba(255, 0, 0), fv::packRgba(0, 255, 0)}));
  // With several textures, per-vertex coordinates read the face's texnumber's; one
  // naming no texture is said, once.
  fv::test::writeFile(d / "two.ply", head + "property float s\nproperty float t\n"
                                            "element face 2\nproperty list uchar int vertex_indices\nproperty uchar texnumber\n"
                                            "end_header\n0 0 0 0.75 0.25\n1 0 0 0.25 0.75\n0 1 0 0.75 0.75\n3 0 1 2 1\n3 0 1 2 7\n");
  const fv::test::Staged two = fv::test::stage(d / "two.ply");
  ASSERT_EQ(two.soup.triangles.size(), 2u);
  EXPECT_EQ(two.soup.triangles[0].c[1], fv::packRgba(128, 128, 128));
  EXPECT_EQ(two.soup.triangles[1].c[1], fv::kDefaultColor);
  ASSERT_EQ(two.warnings.size(), 1u);
  EXPECT_NE(two.warnings[0].find("face 1 has texnumber 7, and the header names 2 TextureFile(s)"), std::string::npos)
      << two.warnings[0];
  // Triangle strips take per-vertex coordinates too.
  fv::test::writeFile(d / "strip.ply", head + "property float s\nproperty float t\n"
                                              "element tristrips 1\nproperty list uchar int vertex_indices\n"
                                              "end_header\n0 0 0 0.75 0.25\n1 0 0 0.25 0.75\n0 1 0 0.75 0.75\n3 0 1 2\n");
  const fv::test::Staged strip = fv::test::stage(d / "strip.ply");
  ASSERT_EQ(strip.soup.triangles.size(), 1u);
  EXPECT_EQ(strip.soup.triangles[0].c[0], fv::packRgba(255, 255, 255));
  EXPECT_EQ(strip.soup.triangles[0].c[2], fv::packRgba(0, 255, 0));
  std::filesystem::remove(d / "a.png");
  const fv::test::Staged lost = fv::test::stage(d / "wedge.ply");
  EXPECT_EQ(lost.soup.triangles[0].c[0], fv::kDefaultColor);
  ASSERT_EQ(lost.warnings.size(), 1u);
  EXPECT_NE(lost.warnings[0].find("a.png"), std::string::npos) << lost.warnings[0];
}

// A soup without normals (four corners in five at a vertex no other face uses) is
// welded by position for them, as OFF is (OffReader.ASoupIsWeldedForItsNormals): by
// index it was flat.
TEST(PlyReader, ASoupIsWeldedForItsNormals) {
  const auto tris = fv::test::soupCylinder(24);
  std::string ply = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(3 * tris.size()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(tris.size()) +
                    "\nproperty list uchar int vertex_indices\nend_header\n";
  ply += fv::test::soupVerticesThenFaces(tris);
  const Read r = readMemory(ply);
  ASSERT_EQ(r.soup.triangles.size(), tris.size());
  EXPECT_LT(fv::test::worstWallDegrees(r), 0.5);
  // Vertices no face uses do not make a mesh a soup (the faces' corners are counted,
  // not the vertices): a cube with 22 of them is shaded as the cube alone.
  const Read alone = readMemory(plyCube(0)), padded = readMemory(plyCube(22));
  ASSERT_EQ(padded.soup.triangles.size(), 12u);
  for (std::size_t i = 0; i < 12; ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(padded.soup.triangles[i].n[k], alone.soup.triangles[i].n[k]) << i;
}
