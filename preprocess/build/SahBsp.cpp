#include <fv/build/SahBsp.h>

#include <fv/build/TriangleClipper.h>

#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <cmath>
#include <memory>

namespace fv {
namespace {

struct Ref {
  std::uint32_t tri;
  float lo[3], hi[3];  // bounds of the triangle's part inside the node's cell
  Aabb box() const {
    Aabb b;
    b.lo = glm::dvec3(lo[0], lo[1], lo[2]);
    b.hi = glm::dvec3(hi[0], hi[1], hi[2]);
    return b;
  }
};

Ref makeRef(std::uint32_t tri, const Aabb& b) {
  // Float bounds rounded outward, so a box never shrinks below its triangle part.
  Ref r;
  r.tri = tri;
  for (int a = 0; a < 3; ++a) {
    r.lo[a] = std::nextafter(static_cast<float>(b.lo[a]), -INFINITY);
    r.hi[a] = std::nextafter(static_cast<float>(b.hi[a]), INFINITY);
  }
  return r;
}

struct BuildNode {
  Aabb cell, bounds;
  std::uint64_t path = 1;
  std::uint32_t level = 0;
  std::uint64_t refCount = 0;
  std::vector<std::uint32_t> leafTris;  // leaves only
  std::unique_ptr<BuildNode> child[2];
};

class Builder {
 public:
  Builder(const std::function<void(std::size_t, glm::dvec3*)>& tri, const BspOptions& o) : mTri(tri), mOpt(o) {}

  void build(BuildNode& node, std::vector<Ref>&& refs, int attempts = 0) {
    node.refCount = refs.size();
    node.bounds = Aabb{};
    for (const Ref& r : refs) node.bounds.grow(r.box());
    node.bounds = Aabb::intersect(node.bounds, node.cell);
    // Split above sqrt(2) leafTris: halves then fall in [0.7, 1.4] leafTris, about
    // leafTris on average ("leaves of about --leaf-tris triangles").
    if (double(refs.size()) <= mOpt.leafTris * 1.4142135623730951 || static_cast<int>(node.level) >= mOpt.maxDepth ||
        attempts > mOpt.maxDepth) {
      makeLeaf(node, refs);
      return;
    }
    int axis = -1;
    double plane = 0.0;
    if (!findSplit(node, refs, &axis, &plane)) {
      makeLeaf(node, refs);  // nothing separates these triangles (all overlap one spot)
      return;
    }
    Aabb cells[2] = {node.cell, node.cell};
    cells[0].hi[axis] = plane;
    cells[1].lo[axis] = plane;
    std::vector<Ref> side[2];
    split(refs, axis, plane, cells, side);
    if (side[0].size() == refs.size() && side[1].size() == refs.size()) {
      makeLeaf(node, refs);  // no progress possible
      return;
    }
    std::vector<Ref>().swap(refs);
    // An empty side is empty space: keep the same node, shrink its cell.
    if (side[0].empty() || side[1].empty()) {
      const int s = side[0].empty() ? 1 : 0;
      node.cell = cells[s];
      build(node, std::move(side[s]), attempts + 1);
      return;
    }
    tbb::task_group tasks;
    for (int s = 0; s < 2; ++s) {
      node.child[s] = std::make_unique<BuildNode>();
      BuildNode& c = *node.child[s];
      c.cell = cells[s];
      c.level = node.level + 1;
      c.path = node.path * 2 + static_cast<std::uint64_t>(s);
    }
    const bool parallel = node.refCount > 50000;
    if (parallel) {
      tasks.run([&] { build(*node.child[0], std::move(side[0])); });
      build(*node.child[1], std::move(side[1]));
      tasks.wait();
    } else {
      build(*node.child[0], std::move(side[0]));
      build(*node.child[1], std::move(side[1]));
    }
  }

 private:
  void makeLeaf(BuildNode& node, const std::vector<Ref>& refs) {
    node.leafTris.reserve(refs.size());
    for (const Ref& r : refs) node.leafTris.push_back(r.tri);
  }

  bool findSplit(const BuildNode& node, const std::vector<Ref>& refs, int* bestAxis, double* bestPlane) const {
    const int B = mOpt.bins;
    double bestCost = INFINITY;
    for (int axis = 0; axis < 3; ++axis) {
      const double lo = node.bounds.lo[axis], hi = node.bounds.hi[axis];
      const double w = (hi - lo) / B;
      if (!(w > 0.0) || !std::isfinite(w)) continue;
      std::vector<std::uint64_t> enter(B, 0), exit(B, 0);
      std::vector<Aabb> bin(B);
      for (const Ref& r : refs) {
        const int b0 = std::clamp(static_cast<int>((r.lo[axis] - lo) / w), 0, B - 1);
        const int b1 = std::clamp(static_cast<int>((r.hi[axis] - lo) / w), 0, B - 1);
        ++enter[b0];
        ++exit[b1];
        const Aabb box = r.box();
        for (int b = b0; b <= b1; ++b) {
          Aabb slab = box;
          slab.lo[axis] = std::max(slab.lo[axis], lo + b * w);
          slab.hi[axis] = std::min(slab.hi[axis], lo + (b + 1) * w);
          bin[b].grow(slab);
        }
      }
      // Sweep: left of plane i + 1 are bins 0..i.
      std::vector<Aabb> right(B);
      std::vector<std::uint64_t> rightCount(B, 0);
      Aabb acc;
      std::uint64_t cnt = 0;
      for (int b = B - 1; b >= 0; --b) {
        acc.grow(bin[b]);
        cnt += exit[b];
        right[b] = acc;
        rightCount[b] = cnt;
      }
      Aabb left;
      std::uint64_t leftCount = 0;
      for (int i = 0; i + 1 < B; ++i) {
        left.grow(bin[i]);
        leftCount += enter[i];
        const double cost = (left.empty() ? 0.0 : left.halfArea() * double(leftCount)) +
                            (right[i + 1].empty() ? 0.0 : right[i + 1].halfArea() * double(rightCount[i + 1]));
        if (leftCount == 0 || rightCount[i + 1] == 0) continue;
        if (cost < bestCost) {
          bestCost = cost;
          *bestAxis = axis;
          *bestPlane = lo + (i + 1) * w;
        }
      }
    }
    return std::isfinite(bestCost);
  }

  void split(const std::vector<Ref>& refs, int axis, double plane, const Aabb cells[2], std::vector<Ref> side[2]) const {
    side[0].reserve(refs.size() / 2 + 16);
    side[1].reserve(refs.size() / 2 + 16);
    glm::dvec3 v[3];
    for (const Ref& r : refs) {
      if (r.hi[axis] <= plane) {
        side[0].push_back(r);
      } else if (r.lo[axis] >= plane) {
        side[1].push_back(r);
      } else {
        // Straddles: each side keeps the bounds of the part inside its cell.
        mTri(r.tri, v);
        for (int s = 0; s < 2; ++s) {
          const Aabb b = Aabb::intersect(clippedBounds(v, cells[s]), cells[s]);
          if (!b.empty()) side[s].push_back(makeRef(r.tri, b));
        }
      }
    }
  }

  const std::function<void(std::size_t, glm::dvec3*)>& mTri;
  BspOptions mOpt;
};

}  // namespace

std::uint64_t mortonCode(const glm::dvec3& p, const Aabb& frame) {
  const glm::dvec3 e = frame.extent();
  std::uint64_t code = 0;
  std::uint32_t q[3];
  for (int a = 0; a < 3; ++a) {
    const double t = e[a] > 0 ? (p[a] - frame.lo[a]) / e[a] : 0.0;
    q[a] = static_cast<std::uint32_t>(std::clamp(t, 0.0, 1.0) * 2097151.0);
  }
  for (int bit = 20; bit >= 0; --bit)
    for (int a = 0; a < 3; ++a) code = (code << 1) | ((q[a] >> bit) & 1u);
  return code;
}

BspTree buildSahBsp(std::size_t triangleCount, const std::function<void(std::size_t, glm::dvec3*)>& triangle,
                    const Aabb& rootCell, const BspOptions& options) {
  BspTree out;
  if (triangleCount == 0) return out;
  std::vector<Ref> refs(triangleCount);
  tbb::parallel_for(std::size_t(0), triangleCount, [&](std::size_t i) {
    glm::dvec3 v[3];
    triangle(i, v);
    Aabb b;
    for (const auto& p : v) b.grow(p);
    refs[i] = makeRef(static_cast<std::uint32_t>(i), Aabb::intersect(b, rootCell));
  });
  BuildNode root;
  root.cell = rootCell;
  Builder(triangle, options).build(root, std::move(refs));

  // Level by level; Morton order of centres within a level, the path as tiebreak.
  std::vector<const BuildNode*> level = {&root}, next;
  std::vector<std::uint32_t> parentOf = {~0u}, nextParent;
  const Aabb frame = root.bounds;
  while (!level.empty()) {
    std::vector<std::size_t> order(level.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::vector<std::uint64_t> key(level.size());
    for (std::size_t i = 0; i < level.size(); ++i) key[i] = mortonCode(level[i]->bounds.center(), frame);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return key[a] != key[b] ? key[a] < key[b] : level[a]->path < level[b]->path;
    });
    next.clear();
    nextParent.clear();
    for (std::size_t i : order) {
      const BuildNode* b = level[i];
      const auto id = static_cast<std::uint32_t>(out.nodes.size());
      BspNode n;
      n.cell = b->cell;
      n.bounds = b->bounds;
      n.level = b->level;
      n.path = b->path;
      n.refs = b->refCount;
      n.parent = parentOf[i];
      if (n.parent != ~0u) {
        BspNode& p = out.nodes[n.parent];
        p.child[p.child[0] == ~0u ? 0 : 1] = id;
      }
      if (!b->child[0]) {
        n.leafRefBegin = static_cast<std::uint32_t>(out.leafRefs.size());
        n.leafRefCount = static_cast<std::uint32_t>(b->leafTris.size());
        out.leafRefs.insert(out.leafRefs.end(), b->leafTris.begin(), b->leafTris.end());
      } else {
        for (const auto& c : b->child) {
          next.push_back(c.get());
          nextParent.push_back(id);
        }
      }
      out.levels = std::max(out.levels, n.level + 1);
      out.nodes.push_back(n);
    }
    level.swap(next);
    parentOf.swap(nextParent);
  }
  // Children were linked in Morton order of the child level; keep left/right meaning.
  for (auto& n : out.nodes)
    if (n.child[1] != ~0u && out.nodes[n.child[0]].path > out.nodes[n.child[1]].path) std::swap(n.child[0], n.child[1]);
  return out;
}

}  // namespace fv
