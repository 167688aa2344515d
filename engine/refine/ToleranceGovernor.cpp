#include <fv/refine/ToleranceGovernor.h>

#include <algorithm>
#include <cmath>

namespace fv {

namespace {
bool active(const GovernorOptions& o) { return o.budgetMs > 0.0 && o.floorPx > 0.0; }
}  // namespace

double ToleranceGovernor::tolerance(const GovernorOptions& o) const {
  if (!active(o)) return o.floorPx;
  return std::clamp(mTolerance, o.floorPx, std::max(o.floorPx, o.ceilingPx));
}

void ToleranceGovernor::update(const GovernorOptions& o, double frameMs) {
  if (!active(o) || !(frameMs >= 0.0)) {  // off, or a NaN time: start over from the floor
    mTolerance = o.floorPx;
    return;
  }
  const double t = tolerance(o);
  const double r = frameMs / o.budgetMs;
  double next = t;
  if (r > 1.0) next = t * std::min(kCoarsenStep, std::sqrt(r));
  else if (r < kRefineBelow) next = t * std::max(kRefineStep, std::sqrt(r / kRefineBelow));
  mTolerance = std::clamp(next, o.floorPx, std::max(o.floorPx, o.ceilingPx));
}

}  // namespace fv
