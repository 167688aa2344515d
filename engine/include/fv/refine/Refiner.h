#pragma once
// View-dependent refinement (paper §5, "Refinement algorithm"), over every tree of
// every forest instance of the scene at once. A node priority queue orders nodes
// front to back; a FIFO occlusion-query queue holds pending hardware queries. A
// popped node is culled if outside the frustum; it stops refinement — and is drawn,
// wrapped in a query — when it is a leaf, when its projected voxel size is within
// the tolerance, or when its children are not resident (then they are requested,
// with the node's projected voxel size as priority; and, beyond the paper, the
// nodes below them the refinement will need next: prefetchBelow()). Otherwise, if it was visible
// last frame its children are pushed at once, else its box is queried and the
// children follow only if the query sees pixels. A node to draw that was found
// hidden last frame has its box queried first, too. Query results are taken when
// ready or when there is nothing else to do. The refiner never waits for I/O.
//
// Drawing the backend holds back (compute splats, resolved in batches) is not in
// the depth buffer yet, so a box query issued behind it would see through it: such
// queries wait until nothing else is left, then go out together after one flush().
// Queries around held-back drawing are answered after the frame's last flush().
//
// Everything about GL and caches sits behind RefineBackend.

#include <fv/render/View.h>
#include <fv/scene/Scene.h>

#include <glm/mat4x4.hpp>

#include <cstdint>
#include <deque>
#include <unordered_map>
#include <vector>

namespace fv {

struct DrawItem {
  std::uint32_t instance = 0;  // index into the instance list given to refine()
  std::uint32_t tree = 0, node = 0;
  float projectedVoxelPx = 0.0f;  // 0 for leaves
  // Leaves: the tolerance they were drawn for (0: full resolution), and what one unit
  // of their tree projects to at their nearest point (for a coarser level's error).
  float tolerancePx = 0.0f;
  float pxPerUnit = 0.0f;
};

class RefineBackend {
 public:
  virtual ~RefineBackend() = default;
  // The node's data can be drawn now (it may upload it to the GPU to say yes, and
  // marks it used).
  virtual bool resident(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node) = 0;
  // The node's data is at hand (in a cache), without marking it used or moving it.
  virtual bool available(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node) {
    return resident(inst, tree, node);
  }
  // Asks for the node's data; larger priorities first.
  virtual void request(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node, float priority) = 0;
  // Draws a node now; with `query`, returns an occlusion query around the drawing, or
  // 0 (the node then counts as visible). Without (occlusion culling off, a frozen
  // cut), returns 0: a query nobody reads costs the driver all the same.
  virtual std::uint32_t draw(const RenderInstance& inst, const DrawItem& item, bool query) = 0;
  // Whether draw() returned this query with its drawing held back: answered only
  // after flush().
  virtual bool heldBack(std::uint32_t /*query*/) const { return false; }
  // Whether drawing since the last flush() is held back: a box query would miss it.
  virtual bool holdingBack() const { return false; }
  // Issues an occlusion query of the node's box; 0 when none can be issued (the eye
  // inside the box, say): the box then counts as visible.
  virtual std::uint32_t queryBox(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node) = 0;
  virtual bool queryReady(std::uint32_t query) = 0;
  // Samples that passed (blocks until known); the query is released.
  virtual std::uint64_t queryResult(std::uint32_t query) = 0;
  // Puts held-back drawing into the depth buffer, for queries issued after it.
  virtual void flush() = 0;
};

// What a coarser tolerance would save, one entry per drawn node that has a parent:
// at any tolerance of at least parentPx the parent stops refinement instead, and
// the frame draws savedPrims fewer primitives (the node's, less its share of the
// parent's). A one-level look-ahead for the frame budget (ToleranceGovernor).
struct CoarserCut {
  float parentPx;
  float savedPrims;
};

struct RefineOptions {
  double tolerancePx = 1.0;  // projected voxel size to stop at; 0: every leaf
  bool occlusionCulling = true;
  bool lookahead = false;    // fill lastCoarser() (the frame budget needs it)
  // Levels below a missing child to ask for as well (prefetchBelow()); 0: only the
  // missing children, as in the paper.
  int prefetchLevels = 3;
};

struct RefineStats {
  std::uint64_t visited = 0, drawn = 0, culledFrustum = 0, culledOcclusion = 0;
  std::uint64_t prims[4] = {0, 0, 0, 0};  // K1a, K1b, K2 voxels; triangles
  std::uint64_t boxQueries = 0, drawQueries = 0, fetchRequests = 0;
  std::uint64_t prefetchRequests = 0;  // of the fetch requests, those below a missing child
  double voxelPxSum = 0.0;  // sum over drawn voxels of their node's projected voxel size
  double maxVoxelPx = 0.0;
  std::uint64_t voxels() const { return prims[0] + prims[1] + prims[2]; }
  double averageVoxelPx() const { return voxels() ? voxelPxSum / double(voxels()) : 0.0; }
};

// The camera of one frame, derived from a View.
struct FrameCamera {
  View view;
  glm::dmat4 viewMatrix{1.0};   // world -> eye
  double focalPx = 1.0;         // pixels per world unit at unit distance
  glm::dvec4 planes[6];         // frustum planes (inside: dot(plane, p) >= 0), world space
  static FrameCamera from(const View& v);
  // Projected size in pixels of `size` world units at the nearest point of a box.
  double projectedSize(double size, const glm::dvec3& lo, const glm::dvec3& hi) const;
  bool outside(const glm::dvec3& lo, const glm::dvec3& hi) const;
};

class Refiner {
 public:
  RefineStats refine(const std::vector<RenderInstance>& instances, const FrameCamera& camera,
                     const RefineOptions& options, RefineBackend& backend);
  // What the last refine() drew, in drawing order (for freeze mode and tests).
  const std::vector<DrawItem>& lastDrawn() const { return mDrawn; }
  // The last refine()'s look-ahead, in drawing order (empty unless asked for).
  const std::vector<CoarserCut>& lastCoarser() const { return mCoarser; }
  std::uint32_t frame() const { return mFrame; }

 private:
  struct Pending {
    double distance;
    std::uint32_t instance, tree, node;
    glm::dvec3 lo, hi;  // world box, computed once when pushed
    double parentPx = 0.0;  // the tolerance at which the parent would have stopped (0: a root)
    bool operator<(const Pending& o) const { return distance > o.distance; }  // nearest first
  };
  enum class Wait : std::uint8_t {
    Children,  // a box query: the children follow if it sees pixels
    Draw,      // a box query: the node is drawn if it sees pixels
    Drawn,     // a query around the node's drawing: visibility for the next frame
  };
  struct Query {
    std::uint32_t id;
    Wait wait;
    Pending node;
    double px;  // the node's projected voxel size
  };
  struct TreeVisibility {
    std::vector<std::uint32_t> visible;  // last frame each node was seen
    std::vector<std::uint32_t> hidden;   // last frame a query found it hidden
  };
  TreeVisibility& visibility(const RenderInstance& inst, std::uint32_t tree);
  void markVisible(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node);
  void markHidden(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node);
  void worldBox(const RenderInstance& inst, std::uint32_t tree, const NodeRecord& r, glm::dvec3* lo, glm::dvec3* hi) const;
  // Speculative prefetch. Refinement goes down one level every two frames where
  // data is missing (a node's children are asked for at the end of the frame that
  // reaches it, arrive during the next, and are drawn in the one after), so a cold
  // start or a jump of the camera takes twice as many frames as levels to reach the
  // tolerance — a 10M-triangle tree has 12 — while the I/O workers wait for the
  // next frame's requests. The tree's index already knows the
  // box and voxel size of every node, so below a missing child this asks for every
  // node in the frustum whose parent projects over the tolerance (the ones the
  // refinement will want once the child is there), `levels` deep, each at its
  // parent's projected voxel size, at most kPrefetchPerFrame a frame.
  static constexpr std::uint32_t kPrefetchPerFrame = 4096;
  void prefetchBelow(std::uint32_t instance, const RenderInstance& inst, std::uint32_t tree, std::uint32_t node, int levels,
                     double tolerance, const FrameCamera& cam, RefineBackend& backend, RefineStats& st);

  std::uint32_t mFrame = 0;
  // Per (instance entity, forest, tree).
  std::unordered_map<std::uint64_t, TreeVisibility> mVisible;
  std::vector<DrawItem> mDrawn;
  std::vector<CoarserCut> mCoarser;
  // Per-frame working sets, kept to reuse their memory: the node heap (front to
  // back), the FIFO of pending queries, box queries waiting for a flush, queries
  // around held-back drawing, and each instance's uniform scale.
  std::vector<Pending> mHeap;
  std::deque<Query> mQueries;
  std::vector<Query> mDeferred, mDeferredBatch, mHeld;
  std::vector<double> mScale;
  std::vector<std::pair<std::uint32_t, int>> mPrefetch;  // prefetchBelow()'s stack: node, depth
  std::uint32_t mPrefetchLeft = 0;                       // this frame's requests left
};

}  // namespace fv
