#pragma once
// Little-endian words of the binary formats (binary STL, GLB), read byte by byte so
// alignment and the host's order do not matter.

#include <cstdint>
#include <cstring>

namespace fv {

inline std::uint32_t loadLe32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24;
}

inline float loadLeFloat(const std::uint8_t* p) {
  const std::uint32_t u = loadLe32(p);
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

}  // namespace fv
