#include <fv/stage/CreaseNormals.h>

#include <fv/format/Octahedral.h>

#include <glm/geometric.hpp>

#include <cmath>

namespace fv {
namespace {

const float kCreaseCos = std::cos(kCreaseDeg * 3.14159265358979f / 180.0f);

// The group whose direction is nearest `unit`'s, and the cosine between them; -1 when
// the vertex has no group yet.
int nearestGroup(const NormalGroups& g, const glm::vec3& unit, float* cosine) {
  int best = -1;
  *cosine = -2.0f;
  for (int i = 0; i < kNormalGroups; ++i) {
    const float len = glm::length(g.sum[i]);
    if (!(len > 0.0f)) continue;
    const float d = glm::dot(g.sum[i] / len, unit);
    if (d > *cosine) *cosine = d, best = i;
  }
  return best;
}

}  // namespace

void addToGroups(NormalGroups& g, const glm::vec3& area) {
  float cosine = 0.0f;
  const int best = nearestGroup(g, glm::normalize(area), &cosine);
  if (best >= 0 && cosine >= kCreaseCos) {
    g.sum[best] += area;
    return;
  }
  for (glm::vec3& s : g.sum)
    if (s == glm::vec3(0.0f)) {
      s = area;
      return;
    }
  g.sum[best] += area;  // more creases at one vertex than groups: the nearest takes it
}

std::uint32_t groupNormal(const NormalGroups& g, const glm::vec3& area) {
  float cosine = 0.0f;
  const int best = nearestGroup(g, glm::normalize(area), &cosine);
  return octEncode(best >= 0 ? g.sum[best] : area);
}

}  // namespace fv
