#pragma once
// Mixes bad triangles evenly into a generator's output, for the staging and
// robustness tests: zero-area (repeated vertex), collinear, exact duplicates, and
// triangles with NaN or infinite vertices. Counts are exact: out of `total` faces,
// round(total * degenerate) are degenerate (split evenly over the three kinds) and
// round(total * nonfinite) non-finite; the generator is asked for goodFaces().

#include <fv/core/Random.h>
#include <fv/gen/MeshBuilder.h>

#include <cstdint>

namespace fv {

struct InjectedCounts {
  std::uint64_t repeatedVertex = 0, collinear = 0, duplicate = 0, nonfinite = 0;
};

class HardCaseInjector final : public MeshBuilder {
 public:
  HardCaseInjector(MeshBuilder& out, std::uint64_t total, double degenerate, double nonfinite, std::uint64_t seed);

  std::uint64_t goodFaces() const { return mGood; }
  std::uint64_t addVertex(const glm::dvec3& p, const glm::vec3& n, std::uint32_t rgba) override;
  void addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) override;
  std::uint64_t vertexCount() const override { return mOut.vertexCount(); }
  std::uint64_t faceCount() const override { return mOut.faceCount(); }
  // Emits whatever bad faces are still owed (when the generator made fewer faces).
  void finish();
  const InjectedCounts& injected() const { return mInjected; }

 private:
  void injectDegenerate();
  void injectNonfinite();

  MeshBuilder& mOut;
  Rng mRng;
  std::uint64_t mGood, mDegenerate, mNonfinite;
  std::uint64_t mGoodSeen = 0, mDegenerateDone = 0, mNonfiniteDone = 0;
  std::uint64_t mLast[3] = {0, 0, 0};
  glm::dvec3 mLastPos{0.0};
  glm::vec3 mLastNormal{0, 0, 1};
  double mScale = 1.0;
  bool mHaveFace = false;
  InjectedCounts mInjected;
};

}  // namespace fv
