#include <fv/refine/ToleranceGovernor.h>

#include <algorithm>
#include <cmath>

namespace fv {

namespace {
bool active(const GovernorOptions& o) { return o.budgetMs > 0.0 && o.floorPx > 0.0; }
}  // namespace

double ToleranceGovernor::tolerance(const GovernorOptions& o) const {
  if (!active(o)) return o.floorPx;
  return std::clamp(mTolerance, o.floorPx, std::max(o.floorPx, std::min(o.ceilingPx, mCap)));
}

void ToleranceGovernor::update(const GovernorOptions& o, double frameMs) {
  if (!active(o) || !(frameMs >= 0.0)) {  // off, or a NaN time: start over from the floor
    *this = ToleranceGovernor();
    mTolerance = o.floorPx;
    return;
  }
  const double t = tolerance(o);
  const double r = frameMs / o.budgetMs;
  double next = t;
  mCap *= kCapRelax;
  if (mLastMs >= 0.0 && t > mLastTolerance * 1.001 && frameMs > mLastMs * kUselessCoarsening) {
    // The last coarsening bought (almost) nothing: this cut is not bound by its
    // primitive count (all leaves, or big splats paying for their area). Go back and
    // stay there until the cap has relaxed again.
    mCap = mLastTolerance;
    next = mLastTolerance;
  } else if (r > 1.0) {
    next = t * std::min(kCoarsenStep, std::sqrt(r));
  } else if (r < kRefineBelow) {
    next = t * std::max(kRefineStep, std::sqrt(r / kRefineBelow));
  }
  mLastTolerance = t;
  mLastMs = frameMs;
  mTolerance = std::clamp(next, o.floorPx, std::max(o.floorPx, std::min(o.ceilingPx, mCap)));
}

}  // namespace fv
