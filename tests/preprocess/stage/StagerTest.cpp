#include <fv/format/Octahedral.h>
#include <fv/stage/Stager.h>

#include <gtest/gtest.h>

#include <cmath>

namespace {
bool keeps(const float a[3], const float b[3], const float c[3], fv::DropReason* why = nullptr) {
  bool keep = false;
  const fv::DropReason r = fv::classifyTriangle(a, b, c, &keep);
  if (why) *why = r;
  return keep;
}
}  // namespace

TEST(Stager, ClassifiesByReason) {
  const float o[3] = {0, 0, 0}, x[3] = {1, 0, 0}, y[3] = {0, 1, 0}, x2[3] = {2, 0, 0};
  const float nan[3] = {NAN, 0, 0}, inf[3] = {0, INFINITY, 0};
  fv::DropReason why;
  EXPECT_TRUE(keeps(o, x, y));
  EXPECT_FALSE(keeps(o, x, nan, &why));
  EXPECT_EQ(why, fv::DropReason::NonFinite);
  EXPECT_FALSE(keeps(inf, x, y, &why));
  EXPECT_EQ(why, fv::DropReason::NonFinite);
  EXPECT_FALSE(keeps(o, x, o, &why));
  EXPECT_EQ(why, fv::DropReason::Degenerate);
  EXPECT_FALSE(keeps(o, x, x2, &why));
  EXPECT_EQ(why, fv::DropReason::Collinear);
}

TEST(Stager, SliversOfAspect1e4Survive) {
  // Slivers up to 20 units long, far from the origin as in the assembly model.
  for (float len : {5.0f, 20.0f})
    for (float at : {0.0f, 100.0f, 200.0f}) {
      const float a[3] = {at, at, 0}, b[3] = {at + len, at, 0}, c[3] = {at + len * 0.5f, at + len * 1e-4f, 0};
      EXPECT_TRUE(keeps(a, b, c)) << len << " at " << at;
    }
}

TEST(Stager, RoundedCollinearTrianglesAreCaught) {
  // p, p + d, p + 2d computed in double and rounded to float: collinear only up to
  // rounding, which is what the test must see through.
  int caught = 0;
  for (int i = 0; i < 1000; ++i) {
    const double px = 50.0 + i * 0.37, py = 80.0 - i * 0.11, pz = 3.0 + i * 0.05;
    const double dx = 0.013 * ((i % 7) - 3), dy = 0.021, dz = -0.008 * (i % 5);
    const float a[3] = {float(px), float(py), float(pz)};
    const float b[3] = {float(px + dx), float(py + dy), float(pz + dz)};
    const float c[3] = {float(px + 2 * dx), float(py + 2 * dy), float(pz + 2 * dz)};
    caught += !keeps(a, b, c);
  }
  EXPECT_EQ(caught, 1000);
}

TEST(Stager, CountsAddUpAndBoundsAreTight) {
  fv::MemorySoup soup;
  fv::Stager s(soup);
  s.beginInput("a", "ply");
  s.anchor({1e7, 0, 0});
  s.anchor({5, 5, 5});  // ignored: the origin is set once
  const fv::StageVertex v0{{0, 0, 0}, fv::kNoNormal, 0}, v1{{1, 0, 0}, fv::kNoNormal, 0}, v2{{0, 2, 0}, fv::kNoNormal, 0};
  const fv::StageVertex bad{{NAN, 0, 0}, fv::kNoNormal, 0};
  s.addTriangle(v0, v1, v2);
  s.addTriangle(v0, v1, bad);
  s.addRejectedFace(fv::DropReason::Degenerate);
  s.endInput();
  s.finish();
  EXPECT_EQ(s.totals().read, 3u);
  EXPECT_EQ(s.totals().kept, 1u);
  EXPECT_EQ(s.totals().droppedTotal(), 2u);
  EXPECT_EQ(s.boundsMin(), glm::dvec3(1e7, 0, 0));
  EXPECT_EQ(s.boundsMax(), glm::dvec3(1e7 + 1, 2, 0));
  // A missing normal becomes the face normal (+z here).
  EXPECT_EQ(soup.triangles[0].n[0], fv::octEncode({0, 0, 1}));
}
