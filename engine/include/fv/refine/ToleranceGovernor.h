#pragma once
// Holds a frame-time budget by moving the pixel tolerance between the user's
// tolerance (the floor: never finer than asked) and a ceiling. The paper's renderer
// keeps a fixed tolerance, so a frame costs what its cut costs: along its inspection
// sequences the frame rate ranged 7x (20 Hz average, 3 Hz worst, §6), and ours swings
// as much when a fly-in passes the distance where the cut turns from voxels to leaves.
// A presenter wants the frame rate held instead, paying in tolerance.
//
// The law: a cut of voxels at tolerance t has about (screen area / t^2) primitives,
// so a frame over budget by a factor r is coarsened at once by sqrt(r); a frame well
// under budget (below kRefineBelow of it) is refined by at most kRefineStep per
// frame, slowly enough that the next frame cannot overshoot the budget (t^-2 of
// kRefineStep is 1.56 < 1 / kRefineBelow), and between the two the tolerance holds:
// it does not flicker, and cuts only pop when the time really changed.
//
// Frame time is not monotone in the tolerance, though: a cut of leaves costs the same
// at any tolerance, and on llvmpipe a compute splat costs its area, so a coarse voxel
// cut can cost more than a fine one (an isosurface fly-in: 120 ms median at 1 px, 86
// at 2 px, 129 at 8 px). A coarsening step that bought less than 3% is undone and
// the tolerance capped there; the cap relaxes 3% a frame, so a changing view is
// tried again within about a second.

namespace fv {

struct GovernorOptions {
  double budgetMs = 0.0;         // frame time to hold; 0: off (the tolerance stays at the floor)
  double floorPx = 1.0;          // the user's tolerance: the finest the governor may ask for
  double ceilingPx = 8.0;        // the coarsest
};

class ToleranceGovernor {
 public:
  static constexpr double kRefineBelow = 0.6;  // refine only when the frame took under this share of the budget
  static constexpr double kRefineStep = 0.8;   // at most this factor finer per frame
  static constexpr double kCoarsenStep = 2.0;  // at most this factor coarser per frame
  static constexpr double kUselessCoarsening = 0.97;  // a coarser frame slower than this share of the last: undone
  static constexpr double kCapRelax = 1.03;           // the learned cap grows by this factor per frame

  // The tolerance to render the next frame at, within the options' bounds (options
  // may change between frames; a floor of 0, full resolution, turns it off).
  double tolerance(const GovernorOptions& o) const;
  // Takes the time of a frame rendered at tolerance(o).
  void update(const GovernorOptions& o, double frameMs);

 private:
  double mTolerance = 0.0;  // 0: not started (the floor)
  double mCap = 1e30;       // coarsening beyond this did not pay (relaxes every frame)
  double mLastTolerance = 0.0, mLastMs = -1.0;  // the previous frame's
};

}  // namespace fv
