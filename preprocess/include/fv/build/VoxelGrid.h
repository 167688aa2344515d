#pragma once
// The regular grid of (approximately) cubical voxels over an inner node's box
// (paper §4.2): side s chosen so that nx * ny * nz is as close as possible to the
// requested voxel count without exceeding it, n_i = max(1, ceil(extent_i / s)). Flat
// or thin boxes get flat or thin grids of cubes, not stretched voxels.

#include <fv/build/Aabb.h>

#include <cstdint>

namespace fv {

struct VoxelGrid {
  glm::dvec3 origin{0.0};
  double side = 1.0;
  int n[3] = {1, 1, 1};

  static VoxelGrid fit(const Aabb& box, std::uint32_t targetVoxels);
  std::uint64_t cells() const { return std::uint64_t(n[0]) * n[1] * n[2]; }
  // Cell of a point (clamped into the grid).
  glm::ivec3 cellOf(const glm::dvec3& p) const;
  std::uint32_t linear(const glm::ivec3& c) const { return std::uint32_t((c.z * n[1] + c.y) * n[0] + c.x); }
  glm::ivec3 unlinear(std::uint32_t i) const {
    return {int(i % std::uint32_t(n[0])), int((i / std::uint32_t(n[0])) % std::uint32_t(n[1])),
            int(i / (std::uint32_t(n[0]) * std::uint32_t(n[1])))};
  }
  // Radius of a voxel's bounding sphere.
  double voxelRadius() const { return side * 0.8660254037844386; }
};

}  // namespace fv
