#pragma once
// Leaf vertex positions on one integer grid per tree: 21 bits per axis packed in 64
// bits (x | y << 21 | z << 42), the grid origin at the tree origin, one step
// IndexHeader::quantStep. Every leaf of a tree quantizes on the same grid, so a point
// two sibling leaves computed alike (the clip of one edge at one plane) lands on the
// same grid point in both: no cracks beyond rounding.

#include <glm/vec3.hpp>

#include <cmath>
#include <cstdint>

namespace fv {

inline constexpr std::uint32_t kLeafGridMax = (1u << 21) - 1;

// The step that spans `extent` (the tree's largest side) with kLeafGridMax steps.
inline double leafGridStep(double extent) { return extent > 0.0 ? extent / kLeafGridMax : 1.0; }

inline std::uint32_t leafGridCoord(double v, double step) {
  const double q = std::floor(v / step + 0.5);
  return q <= 0.0 ? 0u : (q >= kLeafGridMax ? kLeafGridMax : static_cast<std::uint32_t>(q));
}

// `p` relative to the tree origin.
inline std::uint64_t packLeafPosition(const glm::dvec3& p, double step) {
  return std::uint64_t(leafGridCoord(p.x, step)) | (std::uint64_t(leafGridCoord(p.y, step)) << 21) |
         (std::uint64_t(leafGridCoord(p.z, step)) << 42);
}

inline glm::uvec3 unpackLeafGrid(std::uint64_t packed) {
  return {static_cast<std::uint32_t>(packed & kLeafGridMax), static_cast<std::uint32_t>((packed >> 21) & kLeafGridMax),
          static_cast<std::uint32_t>((packed >> 42) & kLeafGridMax)};
}

inline glm::dvec3 unpackLeafPosition(std::uint64_t packed, double step) {
  const glm::uvec3 g = unpackLeafGrid(packed);
  return glm::dvec3(g) * step;
}

}  // namespace fv
