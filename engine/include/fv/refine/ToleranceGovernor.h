#pragma once
// Holds a frame-time budget by moving the pixel tolerance between the user's
// tolerance (the floor: never finer than asked) and a ceiling. The paper's renderer
// keeps a fixed tolerance, so a frame costs what its cut costs: along its inspection
// sequences the frame rate ranged 7x (20 Hz average, 3 Hz worst, §6), and ours swings
// as much when a fly-in passes the distance where the cut turns from voxels to leaves.
// A presenter wants the frame rate held instead, paying in tolerance.
//
// Over budget by a factor r, the frame should draw 1/r of its primitives. The
// refiner's one-level look-ahead (CoarserCut: the tolerance at which each drawn
// node's parent would stand in, and what that saves) gives the smallest tolerance
// that does so, at most kLookaheadStep coarser in one frame (farther ones are
// reached over several). Frame time is not a
// smooth function of the tolerance: a cut of leaves whose parents' voxels project to
// 2 px costs the same at 1 and at 1.9 px, and then drops; a cut of leaves seen close
// up costs the same at any tolerance. So where nothing within the ceiling would save
// primitives the tolerance holds instead of climbing for nothing. Without a
// look-ahead the step is sqrt(r) (a voxel cut's primitives go as 1/t^2), at most
// kCoarsenStep. Fewer primitives need not be faster either: on llvmpipe a compute
// splat costs its area, so a coarser voxel cut can cost as much (an isosurface
// fly-in: 120 ms median at 1 px, 86 at 2 px, 129 at 8 px). A coarsening that cut
// the primitives by 10% or more but bought less than 3% of the frame time is undone
// and the tolerance capped there for kCapFrames frames, after which a changed view
// is tried again; and since on that side of the cost's minimum a finer cut is
// faster, a frame within the budget, or over it at the ceiling, tries a finer step
// every kCapFrames frames (over it below the ceiling with nothing coarser to gain,
// every kProbeOverBudget), and it keeps refining while that pays, capping the
// tolerance where it was slower. Either cap goes at once when a frame at the cap
// finds the view's load (primitives x t^2) kLoadChanged times the one it was learnt
// on: a cap learnt while the cut was still streaming in, or far out on a fly-in.
//
// A frame well under budget (below kRefineBelow of it) is refined by at most
// kRefineStep per frame, slowly enough that the next frame cannot overshoot the
// budget (t^-2 of kRefineStep is 1.56 < 1 / kRefineBelow), and in between the
// tolerance holds: it does not flicker, and cuts only pop when the time changed.

#include <fv/refine/Refiner.h>

#include <vector>

namespace fv {

struct GovernorOptions {
  double budgetMs = 0.0;         // frame time to hold; 0: off (the tolerance stays at the floor)
  double floorPx = 1.0;          // the user's tolerance: the finest the governor may ask for
  double ceilingPx = 4.0;        // the coarsest (on llvmpipe 8 px voxel cuts cost more than 2 px ones)
};

class ToleranceGovernor {
 public:
  static constexpr double kRefineBelow = 0.6;    // refine only when the frame took under this share of the budget
  static constexpr double kRefineStep = 0.8;     // at most this factor finer per frame
  static constexpr double kCoarsenStep = 2.0;    // without a look-ahead: at most this factor coarser per frame
  static constexpr double kLookaheadStep = 4.0;  // with one
  static constexpr double kCrossing = 1.02;      // a parent's projected size is crossed by this margin (the camera moves)
  static constexpr double kFewerPrimitives = 0.9;     // a coarsening that cut the primitives to this share (a finer
                                                      // step that raised them by its inverse) ...
  static constexpr double kUselessCoarsening = 0.97;  // ... yet left the frame slower than this share: undone
  static constexpr int kCapFrames = 30;               // how long an undone coarsening caps the tolerance ...
  static constexpr double kLoadChanged = 2.0;         // ... unless the view's load (primitives x t^2) grows by this factor
  static constexpr int kProbeOverBudget = 8;          // frames between finer tries when over budget, stuck below the ceiling

  // The tolerance to render the next frame at, within the options' bounds (options
  // may change between frames; a floor of 0, full resolution, turns it off).
  double tolerance(const GovernorOptions& o) const;
  // Takes the time of a frame rendered at tolerance(o), with the primitives it drew
  // (0: unknown, which also turns off undoing a useless coarsening and keeping a
  // finer step for being faster) and the refiner's
  // look-ahead for it (nullptr: none).
  void update(const GovernorOptions& o, double frameMs, double primitives = 0.0,
              const std::vector<CoarserCut>* coarser = nullptr);
  // Forgets the last frame (a frame that was not refined, say a frozen cut): the
  // next one is not compared with it.
  void forget() { mLastMs = -1.0; }

 private:
  double upper(const GovernorOptions& o) const;  // the ceiling, or the learned cap under it
  void capAt(double tolerance);                  // for kCapFrames frames, on the last frame's view
  void uncap();
  double lookahead(const GovernorOptions& o, double t, double r, double primitives, const std::vector<CoarserCut>& coarser);

  static constexpr double kNoCap = 1e30;
  double mTolerance = 0.0;  // 0: not started (the floor)
  double mCap = kNoCap;     // coarsening beyond this did not pay, for mCapFrames more frames
  int mCapFrames = 0;
  double mCapLoad = 0.0;  // the view's load (primitives x t^2) the cap was learnt on; 0: unknown
  int mProbe = kCapFrames;  // frames until a finer step is tried within the budget
  double mLastTolerance = 0.0, mLastMs = -1.0, mLastPrimitives = 0.0;  // the previous frame's
  double mLastFloor = 0.0, mLastCeiling = 0.0;  // the bounds it was governed with (a change starts afresh)
  bool mUndone = false;                         // the last step took a coarsening back
  std::vector<CoarserCut> mSorted;  // reused: the look-ahead within reach, by tolerance
};

}  // namespace fv
