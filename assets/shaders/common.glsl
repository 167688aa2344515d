// Shared by every program: octahedral normals (fv/format/Octahedral.h) and the one
// shading model (fv/render/Shading.h), evaluated in the tree's local frame.
#version 450 core

uniform vec3 uSunLocal;   // toward the sun, local frame, unit
uniform vec3 uLight;      // ambient, sun, headlight intensities
uniform int uClassColors; // 1: paint by primitive class (paper Fig. 5)
uniform vec3 uClassTint;

vec3 octDecode(vec2 e) {
  vec3 v = vec3(e, 1.0 - abs(e.x) - abs(e.y));
  if (v.z < 0.0) v.xy = (1.0 - abs(v.yx)) * vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0);
  return normalize(v);
}

// `n` faces the viewer; `toEye` and `sun` are unit.
vec3 shadeWith(vec3 albedo, vec3 n, vec3 toEye, vec3 sun) {
  float k = uLight.x + uLight.y * max(0.0, dot(n, sun)) + uLight.z * max(0.0, dot(n, toEye));
  return min(albedo * k, vec3(1.0));
}

vec3 shade(vec3 albedo, vec3 n, vec3 toEye) {
  // Class colours are lit like albedo, so the shape stays readable (paper Fig. 5).
  return shadeWith(uClassColors != 0 ? uClassTint : albedo, n, toEye, uSunLocal);
}
