#pragma once
// Normals for a mesh that has none, by vertex index: a vertex's normal for a face is
// the area-weighted average of the faces at that vertex within 60 degrees of the
// group's first face (up to four groups a vertex: a cube's corner needs three, an
// octahedron's four), so a CAD part's edges stay sharp and a scan's surface stays
// smooth. Readers that stream add every face first (one pass), then ask for each
// corner's normal (another). A mesh whose faces share no vertex gets flat normals.

#include <glm/vec3.hpp>

#include <cstdint>

namespace fv {

inline constexpr int kNormalGroups = 4;
// Faces meeting at under this angle share a normal.
inline constexpr float kCreaseDeg = 60.0f;

// Sums of the area-weighted normals of a vertex's groups (an unused group is zero),
// and each group's first face's direction (octahedral).
struct NormalGroups {
  glm::vec3 sum[kNormalGroups];
  std::uint32_t seed[kNormalGroups];
};

// Adds a face at the vertex; `area` is its normal times twice its area (finite, non-zero).
void addToGroups(NormalGroups& g, const glm::vec3& area);
// The vertex's normal for that face (octahedral): its group's; the face's own when
// the vertex has none.
std::uint32_t groupNormal(const NormalGroups& g, const glm::vec3& area);

}  // namespace fv
