#pragma once
// Unit normals as two signed 16-bit numbers on the octahedron (Meyer et al. 2010,
// "On floating-point normal vectors"): 4 bytes, error < 0.005 degrees, decodable in a
// shader with a few instructions. Packed little-endian as x | y << 16.

#include <glm/vec3.hpp>

#include <cmath>
#include <cstdint>

namespace fv {

// Marks "this vertex has no normal" in staging; never produced by octEncode (its
// components are -32768, outside the snorm16 range of -32767..32767).
inline constexpr std::uint32_t kNoNormal = 0x80008000u;

inline std::uint32_t octEncode(glm::vec3 n) {
  const float l1 = std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z);
  if (!(l1 > 0.0f) || !std::isfinite(l1)) n = {0.0f, 0.0f, 1.0f};
  else n /= l1;
  float x = n.x, y = n.y;
  if (n.z < 0.0f) {
    const float ox = (1.0f - std::fabs(y)) * (x >= 0.0f ? 1.0f : -1.0f);
    const float oy = (1.0f - std::fabs(x)) * (y >= 0.0f ? 1.0f : -1.0f);
    x = ox;
    y = oy;
  }
  auto q = [](float v) -> std::uint32_t {
    const float c = v < -1.0f ? -1.0f : (v > 1.0f ? 1.0f : v);
    const auto s = static_cast<std::int32_t>(std::lround(c * 32767.0f));
    return static_cast<std::uint32_t>(static_cast<std::uint16_t>(static_cast<std::int16_t>(s)));
  };
  return q(x) | (q(y) << 16);
}

inline glm::vec3 octDecode(std::uint32_t packed) {
  const auto sx = static_cast<std::int16_t>(packed & 0xFFFFu);
  const auto sy = static_cast<std::int16_t>(packed >> 16);
  // A comparison, not std::fmax, which is a library call here (it must mind NaNs;
  // these are never NaN): the staging of a mesh without normals decodes every
  // corner's group.
  float x = sx / 32767.0f, y = sy / 32767.0f;
  x = x < -1.0f ? -1.0f : x;
  y = y < -1.0f ? -1.0f : y;
  const float z = 1.0f - std::fabs(x) - std::fabs(y);
  if (z < 0.0f) {
    const float ox = (1.0f - std::fabs(y)) * (x >= 0.0f ? 1.0f : -1.0f);
    const float oy = (1.0f - std::fabs(x)) * (y >= 0.0f ? 1.0f : -1.0f);
    x = ox;
    y = oy;
  }
  const glm::vec3 v(x, y, z);
  return v / std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
}

}  // namespace fv
