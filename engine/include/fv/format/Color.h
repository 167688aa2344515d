#pragma once
// RGBA8 colours packed little-endian as r | g << 8 | b << 16 | a << 24, which is the
// byte order GL reads with GL_UNSIGNED_BYTE ×4, normalized.

#include <cstdint>

namespace fv {

inline constexpr std::uint32_t packRgba(std::uint8_t r, std::uint8_t g, std::uint8_t b, std::uint8_t a = 255) {
  return std::uint32_t(r) | (std::uint32_t(g) << 8) | (std::uint32_t(b) << 16) | (std::uint32_t(a) << 24);
}

inline constexpr std::uint8_t rgbaChannel(std::uint32_t c, int channel) {
  return static_cast<std::uint8_t>(c >> (8 * channel));
}

// Clamps a [0,1] float to a byte, rounding to nearest; NaN becomes 0.
inline std::uint8_t unitToByte(float v) {
  if (!(v > 0.0f)) return 0;
  if (v >= 1.0f) return 255;
  return static_cast<std::uint8_t>(v * 255.0f + 0.5f);
}

inline constexpr std::uint32_t kDefaultColor = packRgba(200, 200, 200);

// Channel by channel product (a vertex colour under a material's).
inline std::uint32_t modulateRgba(std::uint32_t a, std::uint32_t b) {
  std::uint32_t r = 0;
  for (int ch = 0; ch < 4; ++ch)
    r |= static_cast<std::uint32_t>((rgbaChannel(a, ch) * rgbaChannel(b, ch) + 127) / 255) << (8 * ch);
  return r;
}

}  // namespace fv
