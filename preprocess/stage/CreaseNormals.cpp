#include <fv/stage/CreaseNormals.h>

#include <fv/format/Octahedral.h>

#include <glm/geometric.hpp>

#include <cmath>

namespace fv {
namespace {

const float kCreaseCos = std::cos(kCreaseDeg * 3.14159265358979f / 180.0f);

// The group whose first face's direction is nearest `unit`, and the cosine between
// them; -1 when the vertex has no group yet. A group is chosen by its first face,
// not by its running sum, so a face added to a group is later given that group's
// normal, and a run of gently turning faces cannot drag a group round a crease.
int nearestGroup(const NormalGroup* g, int count, const glm::vec3& unit, float* cosine) {
  int best = -1;
  *cosine = -2.0f;
  for (int i = 0; i < count; ++i) {
    if (g[i].sum == glm::vec3(0.0f)) continue;
    const float d = glm::dot(octDecode(g[i].seed), unit);
    if (d > *cosine) *cosine = d, best = i;
  }
  return best;
}

}  // namespace

bool addToGroups(NormalGroup* g, int count, const glm::vec3& area) {
  const glm::vec3 unit = glm::normalize(area);
  float cosine = 0.0f;
  const int best = nearestGroup(g, count, unit, &cosine);
  if (best >= 0 && cosine >= kCreaseCos) {
    g[best].sum += area;
    return true;
  }
  for (int i = 0; i < count; ++i)
    if (g[i].sum == glm::vec3(0.0f)) {
      g[i].sum = area;
      g[i].seed = octEncode(unit);
      return true;
    }
  if (count < kNormalGroups) return false;
  g[best].sum += area;  // more creases at one vertex than groups: the nearest takes it
  return true;
}

std::uint32_t groupNormal(const NormalGroup* g, int count, const glm::vec3& area) {
  const glm::vec3 unit = glm::normalize(area);
  float cosine = 0.0f;
  const int best = nearestGroup(g, count, unit, &cosine);
  // A group's average may lie far from a member (faces 59 degrees either side of
  // its first are 118 apart): beyond the crease angle the face keeps its own.
  if (best < 0 || glm::dot(glm::normalize(g[best].sum), unit) < kCreaseCos) return octEncode(area);
  return octEncode(g[best].sum);
}

}  // namespace fv
