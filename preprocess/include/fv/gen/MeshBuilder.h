#pragma once
// Where the synthetic generators put their output: indexed triangles with
// per-vertex double positions, normals and colours.

#include <glm/vec3.hpp>

#include <cstdint>

namespace fv {

class MeshBuilder {
 public:
  virtual ~MeshBuilder() = default;
  virtual std::uint64_t addVertex(const glm::dvec3& p, const glm::vec3& n, std::uint32_t rgba) = 0;
  virtual void addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) = 0;
  virtual std::uint64_t vertexCount() const = 0;
  virtual std::uint64_t faceCount() const = 0;
};

}  // namespace fv
