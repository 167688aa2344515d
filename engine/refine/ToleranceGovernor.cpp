#include <fv/refine/ToleranceGovernor.h>

#include <algorithm>
#include <cmath>

namespace fv {

namespace {
bool active(const GovernorOptions& o) { return o.budgetMs > 0.0 && o.floorPx > 0.0; }
double ceiling(const GovernorOptions& o) { return std::max(o.floorPx, o.ceilingPx); }
}  // namespace

double ToleranceGovernor::upper(const GovernorOptions& o) const { return std::max(o.floorPx, std::min(ceiling(o), mCap)); }

double ToleranceGovernor::tolerance(const GovernorOptions& o) const {
  if (!active(o)) return o.floorPx;
  return std::clamp(mTolerance, o.floorPx, upper(o));
}

double ToleranceGovernor::lookahead(const GovernorOptions& o, double t, double r, double primitives,
                                    const std::vector<CoarserCut>& coarser) {
  // The smallest tolerance within reach whose look-ahead saves the primitives over
  // budget; the coarsest useful one when none saves enough; t when none saves any.
  const double reach = std::min({ceiling(o), mCap, t * kLookaheadStep});
  mSorted.clear();
  for (const CoarserCut& c : coarser)
    if (c.parentPx * kCrossing > t && c.parentPx * kCrossing <= reach && c.savedPrims > 0.0f) mSorted.push_back(c);
  std::sort(mSorted.begin(), mSorted.end(), [](const CoarserCut& a, const CoarserCut& b) { return a.parentPx < b.parentPx; });
  const double want = primitives * (1.0 - 1.0 / r);
  double saved = 0.0, next = t;
  for (const CoarserCut& c : mSorted) {
    saved += c.savedPrims;
    next = c.parentPx * kCrossing;
    if (saved >= want) break;
  }
  return next;
}

void ToleranceGovernor::update(const GovernorOptions& o, double frameMs, double primitives,
                               const std::vector<CoarserCut>* coarser) {
  if (!active(o) || !(frameMs >= 0.0)) {  // off, or a NaN time: start over from the floor
    mTolerance = o.floorPx;
    mCap = kNoCap;
    mCapFrames = 0;
    mProbe = kCapFrames;
    mLastMs = -1.0;
    return;
  }
  if (mCapFrames > 0 && --mCapFrames == 0) mCap = kNoCap;
  const double t = tolerance(o);
  const double hi = upper(o);
  const double r = frameMs / o.budgetMs;
  double next = t;
  // A coarsening whose primitives fell while the time did not: the camera's motion
  // changes both (a fly-in adds primitives every frame), so only the pair is telling.
  const bool coarsened = mLastMs >= 0.0 && t > mLastTolerance * 1.001 && primitives > 0.0 &&
                         primitives < mLastPrimitives * kFewerPrimitives;
  const bool refined = mLastMs >= 0.0 && t < mLastTolerance * 0.999;
  if (coarsened && frameMs > mLastMs * kUselessCoarsening) {
    // The last coarsening bought (almost) nothing: the frame is not bound by its
    // primitives there (big splats pay for their area). Back, and capped a while.
    mCap = mLastTolerance;
    mCapFrames = kCapFrames;
    next = mLastTolerance;
  } else if (refined && frameMs < mLastMs * kUselessCoarsening && t > o.floorPx * 1.001 && r >= kRefineBelow) {
    // Finer and faster: past the cost's minimum. Coarser is slower, so cap there,
    // and keep refining while it pays.
    mCap = mLastTolerance;
    mCapFrames = kCapFrames;
    next = t * kRefineStep;
  } else if (r > 1.0 && t < hi * 0.999) {
    next = coarser ? lookahead(o, t, r, primitives, *coarser) : t * std::min(kCoarsenStep, std::sqrt(r));
  } else if (r < kRefineBelow) {
    next = t * std::max(kRefineStep, std::sqrt(r / kRefineBelow));
  } else if (t > o.floorPx * 1.001 && --mProbe <= 0) {
    // Within the budget's band, or over it with coarsening capped: beyond the cost's
    // minimum a finer cut is faster, so a finer step is tried now and then (soon
    // when over budget).
    next = t * kRefineStep;
    mProbe = kCapFrames;
  } else if (r > 1.0) {
    mProbe = std::min(mProbe, kProbeOverBudget);
  }
  mLastTolerance = t;
  mLastMs = frameMs;
  mLastPrimitives = primitives;
  mTolerance = std::clamp(next, o.floorPx, upper(o));
}

}  // namespace fv
