#pragma once
// The one shading model every path uses — GL splats and triangles, the Embree
// reference, the shader fitting's error measure: two-sided Lambert under a
// directional sun plus a headlight, over an ambient term. Colours are linear [0,1].

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <cmath>

namespace fv {

struct Lighting {
  glm::vec3 sunDirection = glm::normalize(glm::vec3(0.45f, 0.3f, 0.84f));  // toward the sun, world space
  float ambient = 0.15f;
  float sun = 0.55f;
  float headlight = 0.40f;
  glm::vec3 background{0.10f, 0.11f, 0.13f};
};

// What the albedo is multiplied by. `n` must already face the viewer (flipped for
// back faces); `toEye` is unit length.
inline float lightFactor(const glm::vec3& n, const glm::vec3& toEye, const Lighting& l) {
  return l.ambient + l.sun * std::fmax(0.0f, glm::dot(n, l.sunDirection)) + l.headlight * std::fmax(0.0f, glm::dot(n, toEye));
}

inline glm::vec3 shadeLambert(const glm::vec3& albedo, const glm::vec3& n, const glm::vec3& toEye, const Lighting& l) {
  return glm::min(albedo * lightFactor(n, toEye, l), glm::vec3(1.0f));
}

}  // namespace fv
