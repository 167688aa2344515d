#include <fv/refine/Refiner.h>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

namespace fv {

namespace {
constexpr double kLargestVoxelPx = 16384.0;  // for the statistics: a voxel that fills any screen
}  // namespace

FrameCamera FrameCamera::from(const View& v) {
  FrameCamera c;
  c.view = v;
  c.viewMatrix = v.viewMatrix();
  const double t = std::tan(v.fovYDeg * 0.5 * 3.14159265358979323846 / 180.0);
  c.focalPx = v.height * 0.5 / t;
  // Planes through the eye (sides) and a near plane just in front of it; no far plane.
  const glm::dvec3 f = v.forward(), r = v.right(), u = v.trueUp();
  const double tx = t * v.aspect(), ty = t;
  const glm::dvec3 n[5] = {glm::normalize(f * tx + r), glm::normalize(f * tx - r), glm::normalize(f * ty + u),
                           glm::normalize(f * ty - u), f};
  for (int i = 0; i < 4; ++i) c.planes[i] = glm::dvec4(n[i], -glm::dot(n[i], v.eye));
  c.planes[4] = glm::dvec4(f, -glm::dot(f, v.eye));
  c.planes[5] = glm::dvec4(0.0, 0.0, 0.0, 1.0);  // always inside
  return c;
}

double FrameCamera::projectedSize(double size, const glm::dvec3& lo, const glm::dvec3& hi) const {
  const glm::dvec3 d = glm::max(glm::max(lo - view.eye, view.eye - hi), glm::dvec3(0.0));
  const double dist = glm::length(d);
  return dist > 0.0 ? size * focalPx / dist : INFINITY;
}

bool FrameCamera::outside(const glm::dvec3& lo, const glm::dvec3& hi) const {
  for (const glm::dvec4& p : planes) {
    // The box corner farthest along the plane normal.
    const glm::dvec3 v(p.x >= 0 ? hi.x : lo.x, p.y >= 0 ? hi.y : lo.y, p.z >= 0 ? hi.z : lo.z);
    if (p.x * v.x + p.y * v.y + p.z * v.z + p.w < 0.0) return true;
  }
  return false;
}

Refiner::TreeVisibility& Refiner::visibility(const RenderInstance& inst, std::uint32_t tree) {
  const std::uint64_t key = (std::uint64_t(inst.entity.id) << 32) ^ (std::uint64_t(inst.forest->id()) << 16) ^ tree;
  TreeVisibility& v = mVisible[key];
  const std::size_t n = inst.forest->trees()[tree].nodes.size();
  if (v.visible.size() != n) {
    v.visible.assign(n, 0);
    v.hidden.assign(n, 0);
  }
  return v;
}

void Refiner::markVisible(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node) {
  auto& vis = visibility(inst, tree).visible;
  const auto& nodes = inst.forest->trees()[tree].nodes;
  for (std::uint32_t n = node; n != kNoNode && vis[n] != mFrame; n = nodes[n].parent) vis[n] = mFrame;
}

void Refiner::markHidden(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node) {
  visibility(inst, tree).hidden[node] = mFrame;
}

void Refiner::worldBox(const RenderInstance& inst, std::uint32_t tree, const NodeRecord& r, glm::dvec3* lo,
                       glm::dvec3* hi) const {
  const IndexHeader& h = inst.forest->trees()[tree].header;
  const glm::dvec3 o(h.origin[0], h.origin[1], h.origin[2]);
  *lo = glm::dvec3(INFINITY);
  *hi = glm::dvec3(-INFINITY);
  for (int k = 0; k < 8; ++k) {
    const glm::dvec3 c = o + glm::dvec3((k & 1) ? r.boundsMax[0] : r.boundsMin[0], (k & 2) ? r.boundsMax[1] : r.boundsMin[1],
                                        (k & 4) ? r.boundsMax[2] : r.boundsMin[2]);
    const glm::dvec3 w = glm::dvec3(inst.world * glm::dvec4(c, 1.0));
    *lo = glm::min(*lo, w);
    *hi = glm::max(*hi, w);
  }
}

void Refiner::prefetchBelow(std::uint32_t instance, const RenderInstance& inst, std::uint32_t tree, std::uint32_t node,
                            int levels, double tolerance, const FrameCamera& cam, RefineBackend& backend, RefineStats& st) {
  const std::vector<NodeRecord>& nodes = inst.forest->trees()[tree].nodes;
  mPrefetch.clear();
  mPrefetch.emplace_back(node, 0);
  while (!mPrefetch.empty()) {
    const auto [n, depth] = mPrefetch.back();
    mPrefetch.pop_back();
    const NodeRecord& r = nodes[n];
    if ((r.flags & kNodeLeaf) || depth >= levels) continue;
    glm::dvec3 lo, hi;
    worldBox(inst, tree, r, &lo, &hi);
    const double px = cam.projectedSize(double(r.voxelSize) * mScale[instance], lo, hi);
    if (tolerance > 0.0 && px <= tolerance) continue;  // it will be drawn itself
    for (std::uint32_t c : r.child) {
      if (c == kNoNode) continue;
      worldBox(inst, tree, nodes[c], &lo, &hi);
      if (cam.outside(lo, hi)) continue;
      if (mPrefetchLeft == 0) return;
      --mPrefetchLeft;
      backend.request(inst, tree, c, static_cast<float>(std::min(px, 1e30)));
      ++st.prefetchRequests;
      mPrefetch.emplace_back(c, depth + 1);
    }
  }
}

RefineStats Refiner::refine(const std::vector<RenderInstance>& instances, const FrameCamera& cam, const RefineOptions& opt,
                            RefineBackend& backend) {
  ++mFrame;
  mPrefetchLeft = kPrefetchPerFrame;
  RefineStats st;
  mDrawn.clear();
  mCoarser.clear();
  std::vector<Pending>& nodes = mHeap;
  std::deque<Query>& queries = mQueries;
  nodes.clear();
  queries.clear();
  mDeferred.clear();
  mHeld.clear();
  mScale.resize(instances.size());
  for (std::size_t i = 0; i < instances.size(); ++i) mScale[i] = std::cbrt(std::fabs(glm::determinant(glm::dmat3(instances[i].world))));

  auto push = [&](std::uint32_t i, std::uint32_t tree, std::uint32_t node, double parentPx) {
    Pending p{0.0, i, tree, node, {}, {}, parentPx};
    worldBox(instances[i], tree, instances[i].forest->trees()[tree].nodes[node], &p.lo, &p.hi);
    p.distance = glm::length(glm::max(glm::max(p.lo - cam.view.eye, cam.view.eye - p.hi), glm::dvec3(0.0)));
    nodes.push_back(p);
    std::push_heap(nodes.begin(), nodes.end());
  };
  for (std::uint32_t i = 0; i < instances.size(); ++i)
    for (std::uint32_t t = 0; t < instances[i].forest->trees().size(); ++t) {
      if (instances[i].forest->trees()[t].nodes.empty()) continue;
      if (backend.resident(instances[i], t, 0)) {
        push(i, t, 0, 0.0);
      } else {
        backend.request(instances[i], t, 0, INFINITY);
        ++st.fetchRequests;
      }
    }

  // The tolerance an instance is refined to (it may scale the frame's); 0: every leaf.
  auto toleranceOf = [&](const RenderInstance& inst) { return opt.tolerancePx * inst.settings.toleranceScale; };
  // px: the node's projected voxel size, which in tolerance units (the instance may
  // scale its tolerance) is where it would stop instead of its children.
  auto pushChildren = [&](const Pending& p, double px) {
    const float scale = instances[p.instance].settings.toleranceScale;
    const double parentPx = scale > 0.0f ? px / scale : px;
    for (std::uint32_t c : instances[p.instance].forest->trees()[p.tree].nodes[p.node].child)
      if (c != kNoNode) push(p.instance, p.tree, c, parentPx);
  };
  auto drawNode = [&](const Pending& p, double px) {
    const RenderInstance& inst = instances[p.instance];
    const NodeRecord& r = inst.forest->trees()[p.tree].nodes[p.node];
    DrawItem item{p.instance, p.tree, p.node, static_cast<float>(std::min(px, 1e30))};
    if (r.flags & kNodeLeaf) {
      item.tolerancePx = static_cast<float>(toleranceOf(inst));
      item.pxPerUnit = static_cast<float>(std::min(cam.projectedSize(mScale[p.instance], p.lo, p.hi), 1e30));
    }
    const std::uint32_t q = backend.draw(inst, item, opt.occlusionCulling);
    mDrawn.push_back(item);
    ++st.drawn;
    for (int c = 0; c < 4; ++c) st.prims[c] += r.count[c];
    if (opt.lookahead && r.parent != kNoNode) {
      const NodeRecord& up = inst.forest->trees()[p.tree].nodes[r.parent];
      const auto prims = [](const NodeRecord& n) { return double(n.count[0]) + n.count[1] + n.count[2] + n.count[3]; };
      const int siblings = (up.child[0] != kNoNode) + (up.child[1] != kNoNode);
      mCoarser.push_back({static_cast<float>(std::min(p.parentPx, 1e30)),
                          static_cast<float>(prims(r) - prims(up) / std::max(1, siblings))});
    }
    if (!(r.flags & kNodeLeaf)) {
      const std::uint64_t vox = std::uint64_t(r.count[0]) + r.count[1] + r.count[2];
      // The eye inside the node's box makes its size infinite: counted as a voxel
      // the size of a large screen, so the frame's average and maximum stay numbers.
      const double statPx = std::min(px, kLargestVoxelPx);
      st.voxelPxSum += statPx * double(vox);
      if (vox) st.maxVoxelPx = std::max(st.maxVoxelPx, statPx);
    }
    if (!q) {
      markVisible(inst, p.tree, p.node);
    } else {
      ++st.drawQueries;
      if (backend.heldBack(q)) mHeld.push_back({q, Wait::Drawn, p, px});
      else queries.push_back({q, Wait::Drawn, p, px});
    }
  };
  // A box query, or its wait for a flush while drawing is held back.
  auto queryBox = [&](const Pending& p, Wait wait, double px, bool mayWait) {
    if (mayWait && backend.holdingBack()) {
      mDeferred.push_back({0, wait, p, px});
      return;
    }
    const std::uint32_t q = backend.queryBox(instances[p.instance], p.tree, p.node);
    if (!q) {  // no query possible: counts as visible
      if (wait == Wait::Draw) drawNode(p, px);
      else pushChildren(p, px);
      return;
    }
    ++st.boxQueries;
    queries.push_back({q, wait, p, px});
  };

  while (!nodes.empty() || !queries.empty() || !mDeferred.empty()) {
    if (!queries.empty() && (nodes.empty() || backend.queryReady(queries.front().id))) {
      const Query q = queries.front();
      queries.pop_front();
      const RenderInstance& inst = instances[q.node.instance];
      if (backend.queryResult(q.id) == 0) {
        if (q.wait != Wait::Drawn) ++st.culledOcclusion;
        markHidden(inst, q.node.tree, q.node.node);
        continue;
      }
      if (q.wait == Wait::Draw) {
        drawNode(q.node, q.px);
        continue;
      }
      markVisible(inst, q.node.tree, q.node.node);
      if (q.wait == Wait::Children) pushChildren(q.node, q.px);
      continue;
    }
    if (nodes.empty()) {
      // Only box queries that waited for held-back drawing are left: flush it, then
      // ask them all against the fuller depth buffer.
      backend.flush();
      std::swap(mDeferred, mDeferredBatch);  // mDeferredBatch was left empty
      for (const Query& d : mDeferredBatch) queryBox(d.node, d.wait, d.px, false);
      mDeferredBatch.clear();
      continue;
    }

    std::pop_heap(nodes.begin(), nodes.end());
    const Pending p = nodes.back();
    nodes.pop_back();
    ++st.visited;
    const RenderInstance& inst = instances[p.instance];
    const NodeRecord& r = inst.forest->trees()[p.tree].nodes[p.node];
    if (cam.outside(p.lo, p.hi)) {
      ++st.culledFrustum;
      continue;
    }
    const bool leaf = r.flags & kNodeLeaf;
    const double px = leaf ? 0.0 : cam.projectedSize(double(r.voxelSize) * mScale[p.instance], p.lo, p.hi);
    const double tolerance = toleranceOf(inst);
    bool stop = leaf || (tolerance > 0.0 && px <= tolerance);  // 0: every leaf
    const std::uint32_t hiddenAt = visibility(inst, p.tree).hidden[p.node];  // 0: never
    const bool hiddenLastFrame = hiddenAt != 0 && hiddenAt + 1 == mFrame;
    if (!stop) {
      // The children are used only when every one is at hand: resident() marks a
      // child used, and the caches keep what was used (LruCache.h), so children kept
      // for a sibling still missing would hold the room that sibling needs, and with
      // full caches the node would never refine.
      bool have[2];
      for (int k = 0; k < 2; ++k) have[k] = r.child[k] == kNoNode || backend.available(inst, p.tree, r.child[k]);
      const bool all = have[0] && have[1];
      bool ready = all;
      // Not below a node found hidden last frame: most of what is behind the front
      // stays hidden, and its reads would wait in line before what shows.
      const bool speculate = opt.prefetchLevels > 0 && !hiddenLastFrame;
      for (int k = 0; k < 2; ++k) {
        const std::uint32_t c = r.child[k];
        if (c == kNoNode) continue;
        if (all) {
          ready &= backend.resident(inst, p.tree, c);  // an upload may still be refused
          continue;
        }
        if (have[k]) continue;
        backend.request(inst, p.tree, c, static_cast<float>(std::min(px, 1e30)));
        ++st.fetchRequests;
        if (speculate) prefetchBelow(p.instance, inst, p.tree, c, opt.prefetchLevels, tolerance, cam, backend, st);
      }
      stop = !ready;
    }
    if (stop) {
      // Found hidden last frame: ask its box before paying for its primitives (a
      // box query costs a few microseconds, a node thousands of splats or triangles).
      if (opt.occlusionCulling && hiddenLastFrame) queryBox(p, Wait::Draw, px, true);
      else drawNode(p, px);
      continue;
    }
    // Visible last frame (or already this frame): no query. Visibility starts at 0,
    // so on the first frame everything counts as visible and nothing is queried.
    if (!opt.occlusionCulling || visibility(inst, p.tree).visible[p.node] + 1 >= mFrame) {
      pushChildren(p, px);
      continue;
    }
    queryBox(p, Wait::Children, px, true);
  }
  // Queries around held-back drawing: answered once it is all in the frame.
  if (!mHeld.empty()) {
    backend.flush();
    for (const Query& q : mHeld) {
      if (backend.queryResult(q.id) != 0) markVisible(instances[q.node.instance], q.node.tree, q.node.node);
      else markHidden(instances[q.node.instance], q.node.tree, q.node.node);
    }
    mHeld.clear();
  }
  return st;
}

}  // namespace fv
