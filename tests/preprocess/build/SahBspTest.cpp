#include <fv/build/SahBsp.h>
#include <fv/build/TriangleClipper.h>
#include <fv/build/VoxelGrid.h>
#include <fv/core/Random.h>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

namespace {

struct Soup {
  std::vector<std::array<glm::dvec3, 3>> t;
  void operator()(std::size_t i, glm::dvec3* v) const {
    for (int k = 0; k < 3; ++k) v[k] = t[i][k];
  }
};

Soup randomSoup(int n, std::uint64_t seed, double size) {
  fv::Rng r(seed);
  Soup s;
  for (int i = 0; i < n; ++i) {
    const glm::dvec3 c(r.uniformD(0, 10), r.uniformD(0, 10), r.uniformD(0, 3));
    std::array<glm::dvec3, 3> t;
    for (auto& v : t) v = c + size * glm::dvec3(r.uniformD(-1, 1), r.uniformD(-1, 1), r.uniformD(-1, 1));
    s.t.push_back(t);
  }
  return s;
}

double clippedArea(const std::array<glm::dvec3, 3>& t, const fv::Aabb& cell) {
  fv::ClipVertex v[3];
  for (int k = 0; k < 3; ++k) v[k] = {t[k], glm::vec3(0, 0, 1), glm::vec4(0), -1, -1};
  std::vector<fv::ClipVertex> poly, scratch;
  if (!fv::clipToCell(v, cell, poly, scratch)) return 0.0;
  glm::dvec3 s(0.0);
  for (std::size_t k = 1; k + 1 < poly.size(); ++k) s += glm::cross(poly[k].p - poly[0].p, poly[k + 1].p - poly[0].p);
  return 0.5 * glm::length(s);
}

}  // namespace

TEST(SahBsp, LeavesAreSmallCellsPartitionTheSurfaceAndOrderIsLevelMorton) {
  const Soup s = randomSoup(20000, 1, 0.15);
  fv::Aabb root;
  for (const auto& t : s.t)
    for (const auto& v : t) root.grow(v);
  fv::BspOptions o;
  o.leafTris = 500;
  const fv::BspTree tree = fv::buildSahBsp(s.t.size(), s, root, o);
  ASSERT_GT(tree.nodes.size(), 40u);
  double total = 0.0, inLeaves = 0.0;
  for (const auto& t : s.t) total += clippedArea(t, root);
  std::uint32_t prevLevel = 0;
  for (std::size_t i = 0; i < tree.nodes.size(); ++i) {
    const fv::BspNode& n = tree.nodes[i];
    EXPECT_GE(n.level, prevLevel);  // level order
    prevLevel = n.level;
    if (i > 0) {
      const fv::BspNode& p = tree.nodes[n.parent];
      EXPECT_TRUE(p.child[0] == i || p.child[1] == i);
      EXPECT_EQ(n.level, p.level + 1);
    }
    if (!n.leaf()) {
      EXPECT_NE(n.child[1], ~0u) << "inner nodes have two children (no empty-space nodes)";
      continue;
    }
    EXPECT_LE(n.leafRefCount, 500 * 1.42);
    for (std::uint32_t k = 0; k < n.leafRefCount; ++k) inLeaves += clippedArea(s.t[tree.leafRefs[n.leafRefBegin + k]], n.cell);
  }
  // Leaf cells do not overlap and cover all of the surface.
  EXPECT_NEAR(inLeaves, total, 1e-9 * total);
}

TEST(SahBsp, SameInputSameTree) {
  const Soup s = randomSoup(5000, 2, 0.3);
  fv::Aabb root;
  for (const auto& t : s.t)
    for (const auto& v : t) root.grow(v);
  fv::BspOptions o;
  o.leafTris = 200;
  const fv::BspTree a = fv::buildSahBsp(s.t.size(), s, root, o), b = fv::buildSahBsp(s.t.size(), s, root, o);
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  EXPECT_EQ(a.leafRefs, b.leafRefs);
  for (std::size_t i = 0; i < a.nodes.size(); ++i) EXPECT_EQ(a.nodes[i].path, b.nodes[i].path);
}

TEST(SahBsp, PileOfCoincidentTrianglesEndsAsOneOversizedLeaf) {
  Soup s;
  for (int i = 0; i < 3000; ++i) s.t.push_back({glm::dvec3(0, 0, 0), glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0)});
  fv::Aabb root;
  root.lo = glm::dvec3(0);
  root.hi = glm::dvec3(1, 1, 0);
  fv::BspOptions o;
  o.leafTris = 100;
  const fv::BspTree t = fv::buildSahBsp(s.t.size(), s, root, o);
  std::size_t refs = 0;
  for (const auto& n : t.nodes)
    if (n.leaf()) refs += n.leafRefCount;
  EXPECT_GE(refs, 3000u);  // every copy is somewhere, and the build terminated
}

TEST(VoxelGrid, CubicVoxelsNearTheTargetCount) {
  for (const glm::dvec3 e : {glm::dvec3(1, 1, 1), glm::dvec3(10, 1, 0.1), glm::dvec3(100, 0, 0), glm::dvec3(3, 7, 0)}) {
    fv::Aabb b;
    b.lo = glm::dvec3(-2);
    b.hi = b.lo + e;
    const fv::VoxelGrid g = fv::VoxelGrid::fit(b, 16384);
    EXPECT_LE(g.cells(), 16384u);
    EXPECT_GE(g.cells(), 16384u / 2) << e.x << " " << e.y << " " << e.z;
    for (int a = 0; a < 3; ++a) EXPECT_GE(g.n[a] * g.side, e[a] * (1 - 1e-12));
    // Every point of the box maps into the grid.
    EXPECT_EQ(g.cellOf(b.hi), glm::ivec3(g.n[0] - 1, g.n[1] - 1, g.n[2] - 1));
    EXPECT_EQ(g.cellOf(b.lo), glm::ivec3(0));
  }
}
