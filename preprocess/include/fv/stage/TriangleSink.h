#pragma once
// What the input readers produce: triangles of StageVertex, positions already made
// relative to the sink's origin. Readers anchor the origin with the first finite
// vertex they meet, so precision follows the model, not its place in the world.

#include <glm/vec3.hpp>

#include <cmath>
#include <cstdint>
#include <string>

namespace fv {

struct StageVertex {
  float p[3];           // position relative to TriangleSink::origin()
  std::uint32_t normal;  // octahedral unit normal, or kNoNormal
  std::uint32_t rgba;    // RGBA8
};
static_assert(sizeof(StageVertex) == 20);

enum class DropReason : int {
  NonFinite = 0,  // a NaN or infinite coordinate
  Degenerate,     // fewer than three distinct vertices (repeated index or position, short face)
  Collinear,      // three distinct but collinear vertices: zero area
  Count
};
const char* dropReasonName(DropReason r);

class TriangleSink {
 public:
  virtual ~TriangleSink() = default;
  // Sets the origin the first time it is called; later calls do nothing.
  virtual void anchor(const glm::dvec3& p) = 0;
  virtual glm::dvec3 origin() const = 0;
  virtual void addTriangle(const StageVertex& a, const StageVertex& b, const StageVertex& c) = 0;
  // A face that could not become a triangle at all (e.g. a polygon of two vertices).
  virtual void addRejectedFace(DropReason reason) = 0;
  // Vertices of the input mesh (for per-vertex figures such as MB per million vertices).
  virtual void addInputVertices(std::uint64_t count) { (void)count; }
  // Something the user should hear that does not stop the read (a texture that
  // cannot be read): one line, naming the file.
  virtual void warn(const std::string& message) { (void)message; }
};

// Sets `out` to `p` as staged: the sink's origin anchored by `p` where it is finite
// (the first call that anchors wins), then `p` relative to it, in float.
inline void stagePosition(TriangleSink& sink, const glm::dvec3& p, float out[3]) {
  if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) sink.anchor(p);
  const glm::dvec3 rel = p - sink.origin();
  out[0] = static_cast<float>(rel.x);
  out[1] = static_cast<float>(rel.y);
  out[2] = static_cast<float>(rel.z);
}

}  // namespace fv
