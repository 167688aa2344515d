#pragma once
// View-dependent refinement (paper §5, "Refinement algorithm"), over every tree of
// every forest instance of the scene at once. A node priority queue orders nodes
// front to back; a FIFO occlusion-query queue holds pending hardware queries. A
// popped node is culled if outside the frustum; it stops refinement — and is drawn,
// wrapped in a query — when it is a leaf, when its projected voxel size is within
// the tolerance, or when its children are not resident (then they are requested,
// with the node's projected voxel size as priority). Otherwise, if it was visible
// last frame its children are pushed at once, else its box is queried and the
// children follow only if the query sees pixels. Query results are taken when
// ready or when there is nothing else to do. The refiner never waits for I/O.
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
};

class RefineBackend {
 public:
  virtual ~RefineBackend() = default;
  // The node's data can be drawn now (it may upload it to the GPU to say yes).
  virtual bool resident(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node) = 0;
  // Asks for the node's data; larger priorities first.
  virtual void request(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node, float priority) = 0;
  // Draws a node now; returns an occlusion query around the drawing, or 0.
  virtual std::uint32_t draw(const RenderInstance& inst, const DrawItem& item) = 0;
  // Issues an occlusion query of the node's box; 0 when none can be issued (the eye
  // inside the box, say): the box then counts as visible.
  virtual std::uint32_t queryBox(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node) = 0;
  virtual bool queryReady(std::uint32_t query) = 0;
  // Samples that passed (blocks until known); the query is released.
  virtual std::uint64_t queryResult(std::uint32_t query) = 0;
  // Called before blocking on a query: make all drawing so far count in queries.
  virtual void flush() = 0;
};

struct RefineOptions {
  double tolerancePx = 1.0;  // projected voxel size to stop at; 0: every leaf
  bool occlusionCulling = true;
};

struct RefineStats {
  std::uint64_t visited = 0, drawn = 0, culledFrustum = 0, culledOcclusion = 0;
  std::uint64_t prims[4] = {0, 0, 0, 0};  // K1a, K1b, K2 voxels; triangles
  std::uint64_t boxQueries = 0, drawQueries = 0, fetchRequests = 0;
  double voxelPxSum = 0.0;  // sum over drawn voxels of their node's projected voxel size
  double maxVoxelPx = 0.0;
  double averageVoxelPx() const {
    const std::uint64_t v = prims[0] + prims[1] + prims[2];
    return v ? voxelPxSum / double(v) : 0.0;
  }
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
  std::uint32_t frame() const { return mFrame; }

 private:
  struct Pending {
    double distance;
    std::uint32_t instance, tree, node;
    glm::dvec3 lo, hi;  // world box, computed once when pushed
    bool operator<(const Pending& o) const { return distance > o.distance; }  // nearest first
  };
  struct Query {
    std::uint32_t id;
    std::uint32_t instance, tree, node;
    bool box;  // box query (children wait on it) or a drawn node's query
  };
  std::vector<std::uint32_t>& visibility(const RenderInstance& inst, std::uint32_t tree);
  void markVisible(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node);
  void worldBox(const RenderInstance& inst, std::uint32_t tree, const NodeRecord& r, glm::dvec3* lo, glm::dvec3* hi) const;

  std::uint32_t mFrame = 0;
  // Last frame each node was seen visible, per (instance entity, forest, tree).
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> mVisible;
  std::vector<DrawItem> mDrawn;
  // Per-frame working sets, kept to reuse their memory: the node heap (front to
  // back), the FIFO of pending queries, and each instance's uniform scale.
  std::vector<Pending> mHeap;
  std::deque<Query> mQueries;
  std::vector<double> mScale;
};

}  // namespace fv
