#pragma once
// Seeded 3D gradient noise (Perlin 2002, "Improving Noise") and fractal sums of it:
// the texture of the synthetic isosurface, drapery and stone.

#include <array>
#include <cstdint>

namespace fv {

class GradientNoise {
 public:
  explicit GradientNoise(std::uint64_t seed);
  // Smooth noise in about [-1, 1], zero at integer lattice points.
  float operator()(float x, float y, float z) const;
  // Sum of `octaves` octaves, each twice the frequency and `gain` times the amplitude.
  float fbm(float x, float y, float z, int octaves, float gain = 0.5f) const;
  // Like fbm of |noise|: sharp creases, as in turbulent mixing.
  float turbulence(float x, float y, float z, int octaves, float gain = 0.5f) const;

 private:
  std::array<std::uint8_t, 512> mPerm{};
};

}  // namespace fv
