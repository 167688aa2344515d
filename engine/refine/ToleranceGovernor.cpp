#include <fv/refine/ToleranceGovernor.h>

#include <algorithm>
#include <cmath>

namespace fv {

namespace {
bool active(const GovernorOptions& o) { return o.budgetMs > 0.0 && o.floorPx > 0.0; }
double ceiling(const GovernorOptions& o) { return std::max(o.floorPx, o.ceilingPx); }
}  // namespace

void ToleranceGovernor::capAt(double tolerance) {
  mCap = tolerance;
  mCapFrames = kCapFrames;
  mCapLoad = mLastPrimitives * mLastTolerance * mLastTolerance;  // learnt from the last frame's view
}

void ToleranceGovernor::uncap() {
  mCap = kNoCap;
  mCapFrames = 0;
  mCapLoad = 0.0;
}

double ToleranceGovernor::upper(const GovernorOptions& o) const { return std::max(o.floorPx, std::min(ceiling(o), mCap)); }

double ToleranceGovernor::tolerance(const GovernorOptions& o) const {
  if (!active(o)) return o.floorPx;
  return std::clamp(mTolerance, o.floorPx, upper(o));
}

double ToleranceGovernor::lookahead(const GovernorOptions& o, double t, double r, double primitives,
                                    const std::vector<CoarserCut>& coarser) {
  // The smallest tolerance whose look-ahead saves the primitives over budget (the
  // coarsest useful one when none saves enough), at most kLookaheadStep beyond t;
  // t when nothing up to the ceiling saves any.
  const double hi = upper(o), reach = std::min(hi, t * kLookaheadStep);
  mSorted.clear();
  for (const CoarserCut& c : coarser)
    if (c.parentPx * kCrossing > t && c.parentPx * kCrossing <= hi && c.savedPrims > 0.0f) mSorted.push_back(c);
  std::sort(mSorted.begin(), mSorted.end(), [](const CoarserCut& a, const CoarserCut& b) { return a.parentPx < b.parentPx; });
  const double want = primitives * (1.0 - 1.0 / r);
  double saved = 0.0, next = t;
  for (const CoarserCut& c : mSorted) {
    saved += c.savedPrims;
    next = c.parentPx * kCrossing;
    if (saved >= want || next >= reach) break;
  }
  return std::min(next, reach);
}

void ToleranceGovernor::update(const GovernorOptions& o, double frameMs, double primitives,
                               const std::vector<CoarserCut>* coarser) {
  const bool boundsChanged = o.floorPx != mLastFloor || ceiling(o) != mLastCeiling;
  mLastFloor = o.floorPx;
  mLastCeiling = ceiling(o);
  const bool usable = active(o) && frameMs >= 0.0;  // not off, not a NaN time
  if (!usable || boundsChanged) {
    // What was learnt is void. Off or a NaN time start over from the floor; new
    // bounds (the +/- keys) keep the tolerance, clamped, and go on from this frame.
    uncap();
    mTolerance = usable ? tolerance(o) : o.floorPx;
    mProbe = kCapFrames;
    mLastMs = -1.0;
    mUndone = false;
    if (!usable) return;
  }
  // The tolerance the frame was rendered at (a cap never lies under it, so releasing
  // one leaves it). At the cap, the view's load against the one the cap was learnt
  // on: primitives x t^2, which a voxel cut keeps whatever the tolerance. Only at the
  // cap's own tolerance, since below it a finer cut that reaches the leaves draws
  // several times the primitives of the same view.
  const double t = tolerance(o);
  const bool grown = mCapLoad > 0.0 && t >= mCap * 0.999 && primitives * t * t > mCapLoad * kLoadChanged;
  if (mCapFrames > 0 && (--mCapFrames == 0 || grown)) {
    // Expired, or learnt on a view that has since grown (a cut still streaming in, a
    // fly-in): what did not pay there says little here.
    uncap();
  }
  const double r = frameMs / o.budgetMs;
  double next = t;
  // A coarsening whose primitives fell while the time did not: the camera's motion
  // changes both (a fly-in adds primitives every frame), so only the pair is telling.
  const bool coarsened = mLastMs >= 0.0 && t > mLastTolerance * 1.001 && primitives > 0.0 &&
                         primitives < mLastPrimitives * kFewerPrimitives;
  // A finer step of ours (not the frame after an undo: that one is faster for
  // having left the useless coarser cut, which says nothing about finer ones) that
  // did draw a finer cut: while its children stream in, a finer tolerance draws what
  // the coarser one did, and a faster frame then is the camera's doing.
  const bool refined = mLastMs >= 0.0 && t < mLastTolerance * 0.999 && !mUndone && primitives > 0.0 &&
                       primitives * kFewerPrimitives > mLastPrimitives;
  mUndone = false;
  bool stuck = false;  // over budget, below the ceiling, with nothing coarser to gain
  if (coarsened && frameMs > mLastMs * kUselessCoarsening) {
    // The last coarsening bought (almost) nothing: the frame is not bound by its
    // primitives there (big splats pay for their area). Back, and capped a while.
    capAt(mLastTolerance);
    mUndone = true;
    next = mLastTolerance;
  } else if (refined && frameMs < mLastMs * kUselessCoarsening && t > o.floorPx * 1.001 && r >= kRefineBelow) {
    // Finer and faster: past the cost's minimum. Coarser is slower, so cap there,
    // and keep refining while it pays.
    capAt(std::min(mCap, mLastTolerance));
    next = t * kRefineStep;
  } else if (r > 1.0) {
    if (t < upper(o) * 0.999) {
      next = coarser ? lookahead(o, t, r, primitives, *coarser) : t * std::min(kCoarsenStep, std::sqrt(r));
      stuck = next <= t;
    }
  } else if (r < kRefineBelow) {
    next = t * std::max(kRefineStep, std::sqrt(r / kRefineBelow));
  }
  if (next == t && r >= kRefineBelow && t > o.floorPx * 1.001) {
    // Within the budget's band, or over it at the ceiling or stuck below it: beyond
    // the cost's minimum a finer cut is faster (and with leaves, finer is free), so a
    // finer step is tried now and then — soon when stuck, where it is likely free; at
    // the ceiling of an ordinary cost it only costs, so rarely there.
    if (stuck) mProbe = std::min(mProbe, kProbeOverBudget);
    if (--mProbe <= 0) {
      next = t * kRefineStep;
      mProbe = kCapFrames;
    }
  }
  mLastTolerance = t;
  mLastMs = frameMs;
  mLastPrimitives = primitives;
  mTolerance = std::clamp(next, o.floorPx, upper(o));
}

}  // namespace fv
