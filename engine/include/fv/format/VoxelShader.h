#pragma once
// The view-dependent voxel shaders of paper §4.2, evaluated for a view direction d
// (unit, from the eye toward the voxel). Each gives the albedo seen along d and the
// normal facing the viewer; shading is then fv::shadeLambert. The GLSL programs in
// assets/shaders mirror these functions line for line.
//   K1 (a and b): a plane with a front and a back material (two-sided Lambert).
//   K2: colour and normal control points for the six axis directions, blended by
//       the squared direction cosines of d (they sum to one).

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <cmath>

namespace fv {

struct K1Shader {
  glm::vec3 normal{0, 0, 1};  // unit; "front" is the side it points to
  glm::vec3 front{0.5f}, back{0.5f};
};

struct K2Shader {
  // Slots +x, -x, +y, -y, +z, -z: what a viewer looking along that direction sees.
  glm::vec3 normal[6];
  glm::vec3 color[6];
};

// The three slots and weights for a view direction d.
inline void k2Weights(const glm::vec3& d, int slot[3], float w[3]) {
  for (int a = 0; a < 3; ++a) {
    slot[a] = 2 * a + (d[a] >= 0.0f ? 0 : 1);
    w[a] = d[a] * d[a];
  }
}

inline void evalK1(const K1Shader& s, const glm::vec3& d, glm::vec3* albedo, glm::vec3* n) {
  const bool front = glm::dot(d, s.normal) < 0.0f;  // the viewer is on the normal's side
  *albedo = front ? s.front : s.back;
  *n = front ? s.normal : -s.normal;
}

inline void evalK2(const K2Shader& s, const glm::vec3& d, glm::vec3* albedo, glm::vec3* n) {
  int slot[3];
  float w[3];
  k2Weights(d, slot, w);
  glm::vec3 c(0.0f), m(0.0f);
  for (int a = 0; a < 3; ++a) {
    c += w[a] * s.color[slot[a]];
    m += w[a] * s.normal[slot[a]];
  }
  const float l = glm::length(m);
  glm::vec3 nn = l > 1e-12f ? m / l : -d;
  // Blends of viewer-facing slot normals can turn away between slots: mirror back.
  const float t = glm::dot(nn, d);
  if (t > 0.0f) nn -= 2.0f * t * d;
  *albedo = c;
  *n = nn;
}

}  // namespace fv
