#pragma once
// The Embree scene of one chunk: every triangle of the chunk, tree-relative float
// positions. Sampling rays of every node are cast against it, so occluders from
// anywhere in the chunk take part (paper §4.2, "against the whole chunk").
//
// Long triangles (slivers, long panels) are cut into pieces no longer than
// maxEdge for the BVH only — same surface, far tighter boxes: a ray no longer
// visits hundreds of overlapping sliver boxes. Hits map back to the original
// triangle and its barycentric coordinates.

#include <fv/stage/StagedSoup.h>

#include <embree3/rtcore.h>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <vector>

namespace fv {

struct SceneHit {
  std::uint32_t triangle;  // index into the chunk's triangles
  float w, u, v;           // barycentric coordinates in that triangle (w = 1 - u - v)
};

class ChunkScene {
 public:
  // maxEdge <= 0: no cutting.
  ChunkScene(RTCDevice device, const std::vector<StagedTriangle>& triangles, const glm::dvec3& toTree,
             double maxEdge = 0.0);
  ~ChunkScene();
  ChunkScene(const ChunkScene&) = delete;
  ChunkScene& operator=(const ChunkScene&) = delete;

  RTCScene scene() const { return mScene; }
  std::size_t pieces() const { return mParent.size(); }
  // The original triangle and its barycentrics for a hit on piece `prim` at (u, v).
  SceneHit resolve(std::uint32_t prim, float u, float v) const {
    const glm::vec2* b = &mBary[std::size_t(prim) * 3];
    const float w = 1.0f - u - v;
    const glm::vec2 uv = w * b[0] + u * b[1] + v * b[2];
    return {mParent[prim], 1.0f - uv.x - uv.y, uv.x, uv.y};
  }

 private:
  RTCScene mScene = nullptr;
  std::vector<std::uint32_t> mParent;  // per piece
  std::vector<glm::vec2> mBary;        // per piece corner: (u, v) in the parent
};

// Creates an Embree device or throws fv::Error with Embree's message.
RTCDevice createEmbreeDevice();

}  // namespace fv
