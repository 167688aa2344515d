#pragma once
// Deterministic random numbers, identical on every platform and standard library
// (std:: distributions are not): SplitMix64 for seeding, PCG32 for streams.

#include <cstdint>

namespace fv {

// Mixes a 64-bit value into a well-distributed one (Steele et al., SplitMix64).
inline constexpr std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Combines a seed with stream identifiers (node id, part id...) into a seed.
inline constexpr std::uint64_t seedFor(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0) {
  return mix64(mix64(seed ^ mix64(a)) ^ mix64(b + 0x632BE59BD9B4E019ull));
}

// PCG32 (O'Neill 2014): small state, good statistics, fast.
class Rng {
 public:
  explicit constexpr Rng(std::uint64_t seed = 1, std::uint64_t stream = 0)
      : mState(0), mInc((mix64(stream) << 1u) | 1u) {
    next();
    mState += mix64(seed);
    next();
  }
  constexpr std::uint32_t next() {
    const std::uint64_t old = mState;
    mState = old * 6364136223846793005ull + mInc;
    const auto xorshifted = static_cast<std::uint32_t>(((old >> 18u) ^ old) >> 27u);
    const auto rot = static_cast<std::uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
  }
  // Uniform in [0, 1).
  float uniform() { return static_cast<float>(next() >> 8) * (1.0f / 16777216.0f); }
  double uniformD() {
    const std::uint64_t hi = next() >> 5, lo = next() >> 6;
    return static_cast<double>(hi * 67108864ull + lo) * (1.0 / 9007199254740992.0);
  }
  // Uniform in [lo, hi).
  float uniform(float lo, float hi) { return lo + (hi - lo) * uniform(); }
  double uniformD(double lo, double hi) { return lo + (hi - lo) * uniformD(); }
  // Uniform integer in [0, n), n > 0 (Lemire's multiply-shift; bias < 2^-32 n).
  std::uint32_t below(std::uint32_t n) {
    return static_cast<std::uint32_t>((static_cast<std::uint64_t>(next()) * n) >> 32);
  }

 private:
  std::uint64_t mState;
  std::uint64_t mInc;
};

}  // namespace fv
