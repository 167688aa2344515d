#include <fv/build/TriangleClipper.h>
#include <fv/core/Random.h>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <set>
#include <tuple>

namespace {

double area(const std::vector<fv::ClipVertex>& poly) {
  glm::dvec3 s(0.0);
  for (std::size_t k = 1; k + 1 < poly.size(); ++k) s += glm::cross(poly[k].p - poly[0].p, poly[k + 1].p - poly[0].p);
  return 0.5 * glm::length(s);
}

fv::ClipVertex vertex(const glm::dvec3& p) { return {p, glm::vec3(0, 0, 1), glm::vec4(255), -1, -1}; }

}  // namespace

TEST(TriangleClipper, SiblingCellsShareBitIdenticalBoundaryPoints) {
  fv::Rng r(11);
  int straddling = 0;
  for (int t = 0; t < 2000; ++t) {
    fv::ClipVertex tri[3];
    for (auto& v : tri) v = vertex({r.uniformD(-1, 1), r.uniformD(-1, 1), r.uniformD(-1, 1)});
    // A parent cell split at x = split; other planes differ per sibling order only
    // through their own bounds (y, z shared), and the parent's x bounds cut first.
    const double split = r.uniformD(-0.3, 0.3);
    fv::Aabb parent;
    parent.lo = {-0.8, r.uniformD(-1, -0.2), -0.9};
    parent.hi = {0.8, r.uniformD(0.2, 1), 0.7};
    fv::Aabb left = parent, right = parent;
    left.hi.x = split;
    right.lo.x = split;
    std::vector<fv::ClipVertex> pl, pr, pp, scratch;
    const bool hasL = fv::clipToCell(tri, left, pl, scratch);
    const bool hasR = fv::clipToCell(tri, right, pr, scratch);
    const bool hasP = fv::clipToCell(tri, parent, pp, scratch);
    // Area is conserved across the split.
    const double a = (hasL ? area(pl) : 0.0) + (hasR ? area(pr) : 0.0);
    EXPECT_NEAR(a, hasP ? area(pp) : 0.0, 1e-12);
    if (!hasL || !hasR) continue;
    ++straddling;
    // Points on the plane: the same doubles on both sides.
    std::set<std::tuple<double, double, double>> onL, onR;
    for (const auto& v : pl)
      if (v.p.x == split) onL.insert({v.p.x, v.p.y, v.p.z});
    for (const auto& v : pr)
      if (v.p.x == split) onR.insert({v.p.x, v.p.y, v.p.z});
    EXPECT_EQ(onL, onR) << "triangle " << t;
    EXPECT_GE(onL.size(), 2u);
  }
  EXPECT_GT(straddling, 300);
}

TEST(TriangleClipper, InsideTriangleIsUntouchedAndOutsideVanishes) {
  fv::ClipVertex tri[3] = {vertex({0.1, 0.1, 0}), vertex({0.5, 0.1, 0}), vertex({0.1, 0.5, 0})};
  fv::Aabb cell;
  cell.lo = glm::dvec3(0);
  cell.hi = glm::dvec3(1);
  std::vector<fv::ClipVertex> poly, scratch;
  ASSERT_TRUE(fv::clipToCell(tri, cell, poly, scratch));
  ASSERT_EQ(poly.size(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(poly[k].p, tri[k].p);
  cell.lo = glm::dvec3(2);
  cell.hi = glm::dvec3(3);
  EXPECT_FALSE(fv::clipToCell(tri, cell, poly, scratch));
}

TEST(TriangleClipper, InfinitePlanesAreSkipped) {
  fv::ClipVertex tri[3] = {vertex({-1e30, 0, 0}), vertex({1e30, 0, 0}), vertex({0, 1e30, 0})};
  fv::Aabb all;
  all.lo = glm::dvec3(-INFINITY);
  all.hi = glm::dvec3(INFINITY);
  std::vector<fv::ClipVertex> poly, scratch;
  ASSERT_TRUE(fv::clipToCell(tri, all, poly, scratch));
  EXPECT_EQ(poly.size(), 3u);
}
