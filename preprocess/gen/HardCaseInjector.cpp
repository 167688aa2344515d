#include <fv/gen/HardCaseInjector.h>

#include <fv/format/Color.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <limits>

namespace fv {

HardCaseInjector::HardCaseInjector(MeshBuilder& out, std::uint64_t total, double degenerate, double nonfinite,
                                   std::uint64_t seed)
    : mOut(out), mRng(seed, 0xBADF00D) {
  mDegenerate = static_cast<std::uint64_t>(std::llround(static_cast<double>(total) * degenerate));
  mNonfinite = static_cast<std::uint64_t>(std::llround(static_cast<double>(total) * nonfinite));
  if (mDegenerate + mNonfinite > total) mNonfinite = total - std::min(total, mDegenerate);
  mGood = total - mDegenerate - mNonfinite;
}

std::uint64_t HardCaseInjector::addVertex(const glm::dvec3& p, const glm::vec3& n, std::uint32_t rgba) {
  if (mOut.vertexCount() > 0) mScale = std::fmax(1e-9, glm::length(p - mLastPos) * 0.5 + mScale * 0.5);
  mLastPos = p;
  mLastNormal = n;
  return mOut.addVertex(p, n, rgba);
}

void HardCaseInjector::addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  mOut.addFace(a, b, c);
  mLast[0] = a;
  mLast[1] = b;
  mLast[2] = c;
  mHaveFace = true;
  ++mGoodSeen;
  if (mGood == 0) return;
  // Error diffusion: after k good faces, exactly floor(k * bad / good) bad ones.
  while (mDegenerateDone < mDegenerate && mDegenerateDone * mGood < mGoodSeen * mDegenerate) injectDegenerate();
  while (mNonfiniteDone < mNonfinite && mNonfiniteDone * mGood < mGoodSeen * mNonfinite) injectNonfinite();
}

void HardCaseInjector::injectDegenerate() {
  const std::uint32_t kind = static_cast<std::uint32_t>(mDegenerateDone % 3);
  ++mDegenerateDone;
  if (kind == 0 || !mHaveFace) {
    if (!mHaveFace) {
      const std::uint64_t v = mOut.addVertex(mLastPos, mLastNormal, kDefaultColor);
      mOut.addFace(v, v, v);
    } else {
      mOut.addFace(mLast[0], mLast[0], mLast[1]);
    }
    ++mInjected.repeatedVertex;
  } else if (kind == 1) {
    // Three distinct points on one line, near the last vertex.
    const glm::dvec3 d = glm::dvec3(mRng.uniformD(-1, 1), mRng.uniformD(-1, 1), mRng.uniformD(-1, 1)) * mScale;
    const std::uint64_t v0 = mOut.addVertex(mLastPos, mLastNormal, kDefaultColor);
    const std::uint64_t v1 = mOut.addVertex(mLastPos + d, mLastNormal, kDefaultColor);
    const std::uint64_t v2 = mOut.addVertex(mLastPos + 2.0 * d, mLastNormal, kDefaultColor);
    mOut.addFace(v0, v1, v2);
    ++mInjected.collinear;
  } else {
    // The same triangle again, its vertices rotated.
    mOut.addFace(mLast[1], mLast[2], mLast[0]);
    ++mInjected.duplicate;
  }
}

void HardCaseInjector::injectNonfinite() {
  ++mNonfiniteDone;
  const double bad[3] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity()};
  glm::dvec3 p = mLastPos;
  p[static_cast<int>(mRng.below(3))] = bad[mRng.below(3)];
  const std::uint64_t v = mOut.addVertex(p, mLastNormal, kDefaultColor);
  if (mHaveFace) mOut.addFace(mLast[0], mLast[1], v);
  else mOut.addFace(v, v, v);
  ++mInjected.nonfinite;
}

void HardCaseInjector::finish() {
  while (mDegenerateDone < mDegenerate) injectDegenerate();
  while (mNonfiniteDone < mNonfinite) injectNonfinite();
}

}  // namespace fv
