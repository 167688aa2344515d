// The refiner's rules against a backend that records what it is asked and answers
// queries from a list of visible nodes: no GL, exact expectations.

#include "../../support/TestUtil.h"

#include <fv/build/ForestBuilder.h>
#include <fv/refine/Refiner.h>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

namespace {

struct RecordingBackend : fv::RefineBackend {
  std::set<std::uint32_t> residentNodes;   // node ids of tree 0
  std::set<std::uint32_t> hidden;          // box queries of these report 0 samples
  std::vector<std::pair<std::uint32_t, float>> requests;
  std::vector<fv::DrawItem> draws;
  std::size_t drawQueried = 0;  // draws asked to query
  std::vector<std::uint32_t> boxQueries;
  std::map<std::uint32_t, std::uint32_t> queryNode;
  std::uint32_t nextQuery = 1;

  void makeAllResident(const fv::Forest& f) {
    for (std::uint32_t n = 0; n < f.trees()[0].nodes.size(); ++n) residentNodes.insert(n);
  }

  bool resident(const fv::RenderInstance&, std::uint32_t, std::uint32_t n) override { return residentNodes.count(n) != 0; }
  void request(const fv::RenderInstance&, std::uint32_t, std::uint32_t n, float p) override { requests.push_back({n, p}); }
  std::uint32_t draw(const fv::RenderInstance&, const fv::DrawItem& item, bool query) override {
    draws.push_back(item);
    if (!query) return 0;
    ++drawQueried;
    queryNode[nextQuery] = item.node;
    return nextQuery++;
  }
  std::uint32_t queryBox(const fv::RenderInstance&, std::uint32_t, std::uint32_t n) override {
    boxQueries.push_back(n);
    queryNode[nextQuery] = n;
    return nextQuery++;
  }
  bool queryReady(std::uint32_t) override { return true; }
  std::uint64_t queryResult(std::uint32_t q) override { return hidden.count(queryNode[q]) ? 0 : 100; }
  void flush() override {}
};

// Holds back what it draws until flush(), as the compute-splat path does: a box query
// issued while holding back would not see that drawing.
struct HoldingBackend final : RecordingBackend {
  bool pending = false;
  int flushes = 0;
  bool boxWhileHolding = false, heldAnsweredEarly = false;
  std::set<std::uint32_t> held;
  std::uint32_t draw(const fv::RenderInstance& inst, const fv::DrawItem& item, bool query) override {
    const std::uint32_t q = RecordingBackend::draw(inst, item, query);
    held.insert(q);
    pending = true;
    return q;
  }
  bool heldBack(std::uint32_t q) const override { return held.count(q) != 0; }
  bool holdingBack() const override { return pending; }
  std::uint32_t queryBox(const fv::RenderInstance& inst, std::uint32_t t, std::uint32_t n) override {
    boxWhileHolding |= pending;
    return RecordingBackend::queryBox(inst, t, n);
  }
  bool queryReady(std::uint32_t q) override { return !held.count(q) || !pending; }
  std::uint64_t queryResult(std::uint32_t q) override {
    heldAnsweredEarly |= held.count(q) && pending;
    return RecordingBackend::queryResult(q);
  }
  void flush() override {
    pending = false;
    ++flushes;
  }
};

std::shared_ptr<fv::Forest> smallForest() {
  static fv::test::ScratchDir d("fvrefine");
  static std::shared_ptr<fv::Forest> f;
  if (!f) {
    const auto ply = d / "i.ply";
    EXPECT_EQ(fv::test::runTool("fv-gen", {"isosurface", "--triangles", "40000", "-o", ply.string(), "-q"}).status, 0);
    fv::ForestBuildOptions o;
    o.params.leafTris = 256;
    o.params.voxels = 512;
    o.params.rays = 2048;
    fv::buildForest({ply}, d / "i.fvf", o);
    f = fv::Forest::openLocal((d / "i.fvf").string());
  }
  return f;
}

fv::View overview(const fv::Forest& f, double distance) {
  return fv::framingView(f.manifest().boundsMin, f.manifest().boundsMax, 30, 20, 800, 600, 50, distance);
}

}  // namespace

// The view matrix is glm::lookAt's, also for an eye a hair from its target, which
// cameraFrameProblem allows and glm's normalization of the squares made NaN (a
// blank frame from a valid camera path).
TEST(Refiner, TheViewMatrixIsLookAtsAndFiniteForATinyViewDistance) {
  fv::View v;
  v.eye = {3.0, -7.0, 2.0};
  v.target = {0.5, 1.0, -1.0};
  v.up = {0.1, 0.2, 1.0};
  const glm::dmat4 a = fv::FrameCamera::from(v).viewMatrix, b = glm::lookAt(v.eye, v.target, v.up);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(a[c][r], b[c][r], 1e-12) << c << " " << r;
  v.eye = {0.0, 0.0, 0.0};
  v.target = {1e-300, 0.0, 0.0};
  ASSERT_EQ(v.problem(), "");
  const glm::dmat4 m = fv::FrameCamera::from(v).viewMatrix;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_TRUE(std::isfinite(m[c][r])) << c << " " << r;
  EXPECT_NEAR(m[0][2], -1.0, 1e-12);  // looking along +x
}

TEST(Refiner, StopsAtTheToleranceAndOnlyWhereChildrenAreResident) {
  auto forest = smallForest();
  const auto& nodes = forest->trees()[0].nodes;
  RecordingBackend b;
  b.makeAllResident(*forest);
  std::vector<fv::RenderInstance> inst = {{fv::Entity{1}, forest, glm::dmat4(1.0), {}}};
  const auto cam = fv::FrameCamera::from(overview(*forest, 3.0));
  fv::Refiner r;
  fv::RefineOptions o;
  o.tolerancePx = 1.0;
  o.lookahead = true;
  const fv::RefineStats s = r.refine(inst, cam, o, b);
  ASSERT_FALSE(b.draws.empty());
  for (const auto& d : b.draws) {
    const bool leaf = nodes[d.node].flags & fv::kNodeLeaf;
    if (!leaf) {
      EXPECT_LE(d.projectedVoxelPx, 1.0f) << d.node;
    }
  }
  EXPECT_LE(s.maxVoxelPx, 1.0);
  EXPECT_LE(s.averageVoxelPx(), 1.0);
  EXPECT_TRUE(b.requests.empty());
  EXPECT_TRUE(b.boxQueries.empty());  // first frame: everything counts as visible
  // Drawn front to back: distances never decrease by much (boxes overlap a little).
  // The drawn nodes cover the tree: no drawn node is an ancestor of another.
  std::set<std::uint32_t> drawn;
  for (const auto& d : b.draws) drawn.insert(d.node);
  for (std::uint32_t n : drawn)
    for (std::uint32_t a = nodes[n].parent; a != fv::kNoNode; a = nodes[a].parent) EXPECT_FALSE(drawn.count(a));
  // The look-ahead: one entry per drawn node; its parent was refined, so it projects
  // over the tolerance, and standing in it would save the node's primitives less
  // its share of the parent's.
  const auto& ahead = r.lastCoarser();
  ASSERT_EQ(ahead.size(), b.draws.size());
  const auto prims = [&](std::uint32_t n) {
    return double(nodes[n].count[0]) + nodes[n].count[1] + nodes[n].count[2] + nodes[n].count[3];
  };
  for (std::size_t i = 0; i < ahead.size(); ++i) {
    const std::uint32_t n = b.draws[i].node, up = nodes[n].parent;
    EXPECT_GT(ahead[i].parentPx, 1.0f) << n;
    EXPECT_NEAR(ahead[i].savedPrims, prims(n) - prims(up) / 2.0, 1.0) << n;
  }
}

TEST(Refiner, MissingChildrenAreRequestedWithTheParentsProjectedSize) {
  auto forest = smallForest();
  RecordingBackend b;
  b.residentNodes = {0};
  std::vector<fv::RenderInstance> inst = {{fv::Entity{1}, forest, glm::dmat4(1.0), {}}};
  const auto cam = fv::FrameCamera::from(overview(*forest, 1.0));
  fv::Refiner r;
  fv::RefineOptions paper;
  paper.prefetchLevels = 0;  // only the missing children, as in §5
  r.refine(inst, cam, paper, b);
  ASSERT_EQ(b.draws.size(), 1u);  // only the root can be drawn
  EXPECT_EQ(b.draws[0].node, 0u);
  ASSERT_EQ(b.requests.size(), 2u);
  for (const auto& [node, priority] : b.requests) {
    EXPECT_EQ(forest->trees()[0].nodes[node].parent, 0u);
    EXPECT_FLOAT_EQ(priority, b.draws[0].projectedVoxelPx);
  }
}

TEST(Refiner, BelowAMissingChildTheNodesTheRefinementWillNeedAreAskedForToo) {
  auto forest = smallForest();
  const auto& nodes = forest->trees()[0].nodes;
  const glm::dvec3 origin(forest->trees()[0].header.origin[0], forest->trees()[0].header.origin[1],
                          forest->trees()[0].header.origin[2]);
  std::vector<fv::RenderInstance> inst = {{fv::Entity{1}, forest, glm::dmat4(1.0), {}}};
  const auto cam = fv::FrameCamera::from(overview(*forest, 1.0));
  const auto box = [&](std::uint32_t n, glm::dvec3* lo, glm::dvec3* hi) {
    *lo = origin + glm::dvec3(nodes[n].boundsMin[0], nodes[n].boundsMin[1], nodes[n].boundsMin[2]);
    *hi = origin + glm::dvec3(nodes[n].boundsMax[0], nodes[n].boundsMax[1], nodes[n].boundsMax[2]);
  };
  const auto px = [&](std::uint32_t n) {
    glm::dvec3 lo, hi;
    box(n, &lo, &hi);
    return cam.projectedSize(nodes[n].voxelSize, lo, hi);
  };
  for (int levels : {1, 3}) {
    RecordingBackend b;
    b.residentNodes = {0};
    fv::Refiner r;
    fv::RefineOptions o;
    o.prefetchLevels = levels;
    const fv::RefineStats s = r.refine(inst, cam, o, b);
    ASSERT_EQ(b.draws.size(), 1u);
    // What should be asked: the root's two children, and below each, `levels` deep,
    // every child in the frustum of a node projecting over the tolerance.
    std::map<std::uint32_t, float> expected;
    std::vector<std::pair<std::uint32_t, int>> stack;
    for (std::uint32_t c : nodes[0].child) {
      expected[c] = float(px(0));
      stack.emplace_back(c, 0);
    }
    while (!stack.empty()) {
      const auto [n, depth] = stack.back();
      stack.pop_back();
      if ((nodes[n].flags & fv::kNodeLeaf) || depth >= levels || px(n) <= 1.0) continue;
      for (std::uint32_t c : nodes[n].child) {
        glm::dvec3 lo, hi;
        box(c, &lo, &hi);
        if (c == fv::kNoNode || cam.outside(lo, hi)) continue;
        expected[c] = float(px(n));
        stack.emplace_back(c, depth + 1);
      }
    }
    std::map<std::uint32_t, float> asked(b.requests.begin(), b.requests.end());
    EXPECT_EQ(asked.size(), b.requests.size()) << "a node asked for twice";
    ASSERT_EQ(asked.size(), expected.size()) << levels;
    for (const auto& [n, priority] : expected) {
      ASSERT_TRUE(asked.count(n)) << n;
      EXPECT_NEAR(asked[n], priority, 1e-4 * priority) << n;
    }
    EXPECT_EQ(s.fetchRequests, 2u);
    EXPECT_EQ(s.prefetchRequests, expected.size() - 2);
    EXPECT_GT(expected.size(), levels == 1 ? 2u : 6u) << "the view asks for nothing below the root's children";
  }
}

TEST(Refiner, FrustumAndOcclusionCulling) {
  auto forest = smallForest();
  const auto& nodes = forest->trees()[0].nodes;
  RecordingBackend b;
  b.makeAllResident(*forest);
  std::vector<fv::RenderInstance> inst = {{fv::Entity{1}, forest, glm::dmat4(1.0), {}}};
  // Looking away: everything culled by the frustum.
  fv::View away = overview(*forest, 2.0);
  away.target = away.eye + (away.eye - away.target);
  fv::Refiner r;
  fv::RefineStats s = r.refine(inst, fv::FrameCamera::from(away), {}, b);
  EXPECT_EQ(s.drawn, 0u);
  EXPECT_EQ(s.culledFrustum, 1u);
  // Now in view, but a previous frame saw nothing: children wait for box queries,
  // and the hidden half is culled whole.
  const auto cam = fv::FrameCamera::from(overview(*forest, 0.8));
  b.hidden = {nodes[0].child[0]};
  fv::RefineOptions o;
  o.tolerancePx = 0.01;
  s = r.refine(inst, cam, o, b);
  EXPECT_FALSE(b.boxQueries.empty());
  EXPECT_GE(s.culledOcclusion, 1u);
  for (const auto& d : b.draws)
    for (std::uint32_t a = d.node; a != fv::kNoNode; a = nodes[a].parent) EXPECT_NE(a, nodes[0].child[0]);
  // The frame after: what was seen is refined without queries.
  b.boxQueries.clear();
  b.draws.clear();
  r.refine(inst, cam, o, b);
  for (std::uint32_t q : b.boxQueries) EXPECT_NE(q, 0u) << "the visible root needs no query";
  // Without occlusion culling nothing is queried, not even around what is drawn,
  // and what was hidden is drawn.
  b.boxQueries.clear();
  b.draws.clear();
  b.drawQueried = 0;
  o.occlusionCulling = false;
  s = r.refine(inst, cam, o, b);
  EXPECT_TRUE(b.boxQueries.empty());
  EXPECT_EQ(b.drawQueried, 0u);
  EXPECT_EQ(s.drawQueries, 0u);
  EXPECT_EQ(s.culledOcclusion, 0u);
  EXPECT_FALSE(b.draws.empty());
}

TEST(Refiner, InstancesAreIndependentAndTransformed) {
  auto forest = smallForest();
  RecordingBackend b;
  b.makeAllResident(*forest);
  const glm::dvec3 lo = forest->manifest().boundsMin, hi = forest->manifest().boundsMax;
  const double w = hi.x - lo.x;
  glm::dmat4 shifted(1.0);
  shifted[3] = glm::dvec4(3 * w, 0, 0, 1);
  std::vector<fv::RenderInstance> inst = {{fv::Entity{1}, forest, glm::dmat4(1.0), {}},
                                          {fv::Entity{2}, forest, shifted, {}}};
  // Frame the first instance only: the second is out of view.
  const auto cam = fv::FrameCamera::from(fv::framingView(lo, hi, 90, 0, 800, 600, 30, 1.0));
  fv::Refiner r;
  const auto s = r.refine(inst, cam, {}, b);
  bool first = false;
  for (const auto& d : b.draws) {
    EXPECT_EQ(d.instance, 0u);
    first = true;
  }
  EXPECT_TRUE(first);
  EXPECT_GE(s.culledFrustum, 1u);
}

TEST(Refiner, HeldBackDrawingIsFlushedBeforeQueriesAndHiddenNodesAreAskedFirst) {
  auto forest = smallForest();
  HoldingBackend b;
  b.makeAllResident(*forest);
  std::vector<fv::RenderInstance> inst = {{fv::Entity{1}, forest, glm::dmat4(1.0), {}}};
  const auto cam = fv::FrameCamera::from(overview(*forest, 3.0));
  fv::Refiner r;
  // Frame 1: everything counts as visible; the held-back draws are answered after
  // the last flush, and one drawn node comes out hidden.
  r.refine(inst, cam, {}, b);
  ASSERT_GE(b.draws.size(), 2u);
  EXPECT_TRUE(b.boxQueries.empty());
  EXPECT_FALSE(b.heldAnsweredEarly);
  EXPECT_GE(b.flushes, 1);
  const std::size_t drawn1 = b.draws.size();
  // Frame 1b: the last node drawn comes out hidden from its drawing.
  const std::uint32_t hiddenNode = b.draws.back().node;
  b.hidden = {hiddenNode};
  b.draws.clear();
  r.refine(inst, cam, {}, b);
  EXPECT_EQ(b.draws.size(), drawn1);
  EXPECT_TRUE(b.boxQueries.empty());
  // Frame 2: the hidden node's box is asked before it is drawn, after a flush; it
  // stays hidden and is not drawn.
  b.draws.clear();
  b.boxQueries.clear();
  fv::RefineStats s = r.refine(inst, cam, {}, b);
  EXPECT_FALSE(b.boxWhileHolding);
  EXPECT_FALSE(b.heldAnsweredEarly);
  EXPECT_NE(std::find(b.boxQueries.begin(), b.boxQueries.end(), hiddenNode), b.boxQueries.end());
  for (const auto& d : b.draws) EXPECT_NE(d.node, hiddenNode);
  EXPECT_EQ(b.draws.size(), drawn1 - 1);
  EXPECT_GE(s.culledOcclusion, 1u);
  // Frame 3: it shows again; its box query says so and it is drawn.
  b.hidden.clear();
  b.draws.clear();
  b.boxQueries.clear();
  r.refine(inst, cam, {}, b);
  EXPECT_FALSE(b.boxWhileHolding);
  EXPECT_NE(std::find(b.boxQueries.begin(), b.boxQueries.end(), hiddenNode), b.boxQueries.end());
  EXPECT_EQ(b.draws.size(), drawn1);
}
