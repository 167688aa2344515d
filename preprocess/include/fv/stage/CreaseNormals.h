#pragma once
// Normals for a mesh that has none: a vertex's normal for a face is the weighted
// average of the faces at that vertex in its group: a face joins the first group
// whose first face is within 60 degrees of it, or starts one (up to four groups a
// vertex: a cube's corner needs three, an octahedron's four), so a CAD part's edges
// stay sharp and a scan's surface stays smooth, and each face is given the average
// of the faces it was grouped with. Readers that stream
// add every face first (one pass), then ask for each corner's normal (another). By
// vertex index (NormalGroups, or compactly CreaseTable.h); by position for soups,
// whose faces share no index (WeldingSink.h), on the same groups.

#include <fv/format/Octahedral.h>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <cmath>
#include <cstdint>

namespace fv {

inline constexpr int kNormalGroups = 4;
// Faces meeting at under this angle share a normal.
inline constexpr float kCreaseDeg = 60.0f;

// The sum of a group's weighted normals (zero: the group is unused) and its
// first face's direction (octahedral).
struct NormalGroup {
  glm::vec3 sum;
  std::uint32_t seed;
};

// A vertex's groups, for readers that keep a table of them by index.
struct NormalGroups {
  NormalGroup group[kNormalGroups];
};

// Adds a face at a vertex of `count` groups (1 to kNormalGroups, unused ones zero);
// `area` is its normal times its weight there, twice its area by index, its angle
// at the vertex by position (finite, non-zero). False, and nothing
// added, when the face wants a group of its own and all `count` are in use while
// fewer than kNormalGroups: the caller gives the vertex more and asks again.
// `unit` is normalize(area), for callers that give one face to several vertices.
bool addToGroups(NormalGroup* g, int count, const glm::vec3& area, const glm::vec3& unit);
bool addToGroups(NormalGroup* g, int count, const glm::vec3& area);
// The vertex's normal for that face (octahedral): its group's; the face's own when
// the vertex has none.
std::uint32_t groupNormal(const NormalGroup* g, int count, const glm::vec3& area, const glm::vec3& unit);
// The group a face of direction `unit` (normalized) belongs to once every face has
// been added, the one whose normal groupNormal gives it; -1 when the vertex has none.
int groupOf(const NormalGroup* g, int count, const glm::vec3& unit);
// groupNormal for the face's group `i` (groupOf's, -1 for none), for a caller that
// wants the group too.
std::uint32_t groupNormalAt(const NormalGroup* g, int i, const glm::vec3& area, const glm::vec3& unit);
std::uint32_t groupNormal(const NormalGroup* g, int count, const glm::vec3& area);
// The normal a vertex of one group gives a face, from its group's normalized sum
// and encoded normal (CreaseTable's finished slots): with one group, a face is
// always given that group (it joined it), unless the average lies beyond the crease
// angle from it; this is groupNormal(g, 1, ...) without its decoding.
inline std::uint32_t oneGroupNormal(const glm::vec3& sumUnit, std::uint32_t encoded, const glm::vec3& area,
                                    const glm::vec3& unit);

inline const float kCreaseCos = std::cos(kCreaseDeg * 3.14159265358979f / 180.0f);

inline std::uint32_t oneGroupNormal(const glm::vec3& sumUnit, std::uint32_t encoded, const glm::vec3& area,
                                    const glm::vec3& unit) {
  if (sumUnit == glm::vec3(0.0f)) return octEncode(area);  // no group: the face's own
  return glm::dot(sumUnit, unit) < kCreaseCos ? octEncode(area) : encoded;
}

inline void addToGroups(NormalGroups& g, const glm::vec3& area) { addToGroups(g.group, kNormalGroups, area); }
inline std::uint32_t groupNormal(const NormalGroups& g, const glm::vec3& area) {
  return groupNormal(g.group, kNormalGroups, area);
}

}  // namespace fv
