#include <fv/gen/Noise.h>

#include <fv/core/Random.h>

#include <cmath>

namespace fv {
namespace {

inline float fade(float t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }
inline float lerp(float t, float a, float b) { return a + t * (b - a); }
inline float grad(std::uint8_t hash, float x, float y, float z) {
  const int h = hash & 15;
  const float u = h < 8 ? x : y;
  const float v = h < 4 ? y : (h == 12 || h == 14 ? x : z);
  return ((h & 1) ? -u : u) + ((h & 2) ? -v : v);
}

}  // namespace

GradientNoise::GradientNoise(std::uint64_t seed) {
  Rng rng(seed, 0x6E6F697365ull);
  std::array<std::uint8_t, 256> p{};
  for (int i = 0; i < 256; ++i) p[i] = static_cast<std::uint8_t>(i);
  for (int i = 255; i > 0; --i) std::swap(p[i], p[rng.below(static_cast<std::uint32_t>(i + 1))]);
  for (int i = 0; i < 512; ++i) mPerm[i] = p[i & 255];
}

float GradientNoise::operator()(float x, float y, float z) const {
  const float fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const int X = static_cast<int>(fx) & 255, Y = static_cast<int>(fy) & 255, Z = static_cast<int>(fz) & 255;
  x -= fx;
  y -= fy;
  z -= fz;
  const float u = fade(x), v = fade(y), w = fade(z);
  const auto& P = mPerm;
  const int A = P[X] + Y, AA = P[A] + Z, AB = P[A + 1] + Z;
  const int B = P[X + 1] + Y, BA = P[B] + Z, BB = P[B + 1] + Z;
  return lerp(w,
              lerp(v, lerp(u, grad(P[AA], x, y, z), grad(P[BA], x - 1, y, z)),
                   lerp(u, grad(P[AB], x, y - 1, z), grad(P[BB], x - 1, y - 1, z))),
              lerp(v, lerp(u, grad(P[AA + 1], x, y, z - 1), grad(P[BA + 1], x - 1, y, z - 1)),
                   lerp(u, grad(P[AB + 1], x, y - 1, z - 1), grad(P[BB + 1], x - 1, y - 1, z - 1))));
}

float GradientNoise::fbm(float x, float y, float z, int octaves, float gain) const {
  float sum = 0.0f, amp = 1.0f;
  for (int o = 0; o < octaves; ++o) {
    // A fixed offset per octave keeps lattice zeros of octaves from lining up.
    sum += amp * (*this)(x + 17.13f * o, y - 9.71f * o, z + 3.37f * o);
    x *= 2.0f;
    y *= 2.0f;
    z *= 2.0f;
    amp *= gain;
  }
  return sum;
}

float GradientNoise::turbulence(float x, float y, float z, int octaves, float gain) const {
  float sum = 0.0f, amp = 1.0f;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * std::fabs((*this)(x + 17.13f * o, y - 9.71f * o, z + 3.37f * o));
    x *= 2.0f;
    y *= 2.0f;
    z *= 2.0f;
    amp *= gain;
  }
  return sum;
}

}  // namespace fv
