#include <fv/stage/CreaseNormals.h>

#include <fv/format/Octahedral.h>

#include <glm/geometric.hpp>

#include <cmath>

namespace fv {
namespace {

// The first group (in the order they were made) whose first face's direction is
// within the crease angle of `unit`, or -1. Chosen so, not as the nearest, a face is
// given in the second pass the group it was added to in the first: groups made
// after it come later in the order, and one made by it is within reach (its own
// direction) where no earlier one was. The nearest would pick a later group whose
// first face is nearer (faces 0, 50 and 98 degrees round a point: the 50 was added
// to the first and then given the third's normal). A group is chosen by its first
// face, not its running sum, so a run of gently turning faces cannot drag a group
// round a crease.
int firstWithin(const NormalGroup* g, int count, const glm::vec3& unit) {
  for (int i = 0; i < count; ++i)
    if (g[i].sum != glm::vec3(0.0f) && glm::dot(octDecode(g[i].seed), unit) >= kCreaseCos) return i;
  return -1;
}

// The group whose first face's direction is nearest `unit`; -1 when the vertex has
// none yet.
int nearestGroup(const NormalGroup* g, int count, const glm::vec3& unit) {
  int best = -1;
  float cosine = -2.0f;
  for (int i = 0; i < count; ++i) {
    if (g[i].sum == glm::vec3(0.0f)) continue;
    const float d = glm::dot(octDecode(g[i].seed), unit);
    if (d > cosine) cosine = d, best = i;
  }
  return best;
}

}  // namespace

bool addToGroups(NormalGroup* g, int count, const glm::vec3& area) {
  return addToGroups(g, count, area, glm::normalize(area));
}

bool addToGroups(NormalGroup* g, int count, const glm::vec3& area, const glm::vec3& unit) {
  // A face too small for its direction in float (an area of 1e-45 normalizes to
  // NaN) belongs to no group and would start ones that nothing could join.
  if (!std::isfinite(unit.x + unit.y + unit.z)) return true;
  if (const int i = firstWithin(g, count, unit); i >= 0) {
    g[i].sum += area;
    return true;
  }
  for (int i = 0; i < count; ++i)
    if (g[i].sum == glm::vec3(0.0f)) {
      g[i].sum = area;
      g[i].seed = octEncode(unit);
      return true;
    }
  if (count < kNormalGroups) return false;
  // More creases at one vertex than groups: the nearest takes it.
  if (const int i = nearestGroup(g, count, unit); i >= 0) g[i].sum += area;
  return true;
}

std::uint32_t groupNormal(const NormalGroup* g, int count, const glm::vec3& area) {
  return groupNormal(g, count, area, glm::normalize(area));
}

int groupOf(const NormalGroup* g, int count, const glm::vec3& unit) {
  const int i = firstWithin(g, count, unit);
  return i >= 0 ? i : nearestGroup(g, count, unit);  // the groups were full when it came
}

std::uint32_t groupNormal(const NormalGroup* g, int count, const glm::vec3& area, const glm::vec3& unit) {
  return groupNormalAt(g, groupOf(g, count, unit), area, unit);
}

std::uint32_t groupNormalAt(const NormalGroup* g, int i, const glm::vec3& area, const glm::vec3& unit) {
  // A group's average may lie far from a member (faces 59 degrees either side of
  // its first are 118 apart): beyond the crease angle the face keeps its own.
  if (i < 0 || glm::dot(glm::normalize(g[i].sum), unit) < kCreaseCos) return octEncode(area);
  return octEncode(g[i].sum);
}

}  // namespace fv
