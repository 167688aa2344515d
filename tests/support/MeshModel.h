#pragma once
// A model as one indexed triangle mesh in memory — the input of the geometric
// simplification peers (meshoptimizer) and of the plain GL mesh renderer. Vertices
// are welded where position, normal and colour all agree, which restores the
// sharing a staged soup dropped.

#include <fv/stage/StagedSoup.h>

#include <glm/vec3.hpp>

#include <cstdint>
#include <vector>

namespace fv {

struct MeshModel {
  glm::dvec3 origin{0.0};                // positions are relative to it
  std::vector<glm::vec3> positions;
  std::vector<std::uint32_t> normals;    // octahedral snorm16 x2 (fv/format/Octahedral.h)
  std::vector<std::uint32_t> colors;     // RGBA8
  std::vector<std::uint32_t> indices;    // 3 per triangle
  std::size_t triangles() const { return indices.size() / 3; }
};

MeshModel weldSoup(const std::vector<StagedTriangle>& soup, const glm::dvec3& origin);

enum class Simplifier { Simplify, Sloppy };
// The whole mesh simplified towards `targetTriangles` with no error limit:
// meshopt_simplify (edge collapses that keep topology and attribute seams) or
// meshopt_simplifySloppy (vertex clustering). Unused vertices are dropped. The
// topology-preserving simplifier may stop above the target (it cannot join parts).
MeshModel simplifyMesh(const MeshModel& mesh, std::size_t targetTriangles, Simplifier how);

}  // namespace fv
