#include <fv/refine/ToleranceGovernor.h>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace {

fv::GovernorOptions budget(double ms, double floorPx = 1.0, double ceilingPx = 8.0) {
  fv::GovernorOptions o;
  o.budgetMs = ms;
  o.floorPx = floorPx;
  o.ceilingPx = ceilingPx;
  return o;
}

// A renderer whose frame time is a fixed part plus primitives in proportion to
// 1 / tolerance^2, as a voxel cut's are.
double frameMs(double tolerance, double fixedMs, double msAtOnePx) { return fixedMs + msAtOnePx / (tolerance * tolerance); }

}  // namespace

TEST(ToleranceGovernor, OffKeepsTheFloor) {
  fv::ToleranceGovernor g;
  const fv::GovernorOptions off = budget(0.0, 1.5);
  for (int i = 0; i < 5; ++i) g.update(off, 1000.0);
  EXPECT_EQ(g.tolerance(off), 1.5);
  // Full resolution (floor 0) is never governed.
  const fv::GovernorOptions full = budget(10.0, 0.0);
  g.update(full, 1000.0);
  EXPECT_EQ(g.tolerance(full), 0.0);
}

TEST(ToleranceGovernor, StaysWithinFloorAndCeiling) {
  fv::ToleranceGovernor g;
  const fv::GovernorOptions o = budget(10.0, 1.0, 4.0);
  for (int i = 0; i < 20; ++i) g.update(o, frameMs(g.tolerance(o), 0.0, 1e6));
  EXPECT_EQ(g.tolerance(o), 4.0);
  for (int i = 0; i < 40; ++i) g.update(o, 0.0);
  EXPECT_EQ(g.tolerance(o), 1.0);
  // A NaN time restarts from the floor instead of poisoning the state.
  g.update(o, 1e6);
  g.update(o, std::nan(""));
  EXPECT_EQ(g.tolerance(o), 1.0);
  // Raising the floor above the governed value takes effect at once.
  EXPECT_EQ(g.tolerance(budget(10.0, 3.0, 4.0)), 3.0);
}

TEST(ToleranceGovernor, CoarsensAtOnceAndRefinesWithoutOvershooting) {
  fv::ToleranceGovernor g;
  const fv::GovernorOptions o = budget(50.0, 1.0, 16.0);
  // 400 ms at 1 px: over budget 8x. The first step is capped at kCoarsenStep.
  g.update(o, frameMs(1.0, 0.0, 400.0));
  EXPECT_DOUBLE_EQ(g.tolerance(o), fv::ToleranceGovernor::kCoarsenStep);
  std::vector<double> ms;
  for (int i = 0; i < 30; ++i) {
    const double t = frameMs(g.tolerance(o), 0.0, 400.0);
    ms.push_back(t);
    g.update(o, t);
  }
  // Converged within a few frames onto the budget, and from then on no frame over it.
  for (std::size_t i = 3; i < ms.size(); ++i) EXPECT_LE(ms[i], 50.0 * 1.0001) << i;
  EXPECT_GT(ms.back(), 50.0 * fv::ToleranceGovernor::kRefineBelow * 0.999);
  // The cut gets cheap (the camera backs off): refined step by step, each frame
  // still within budget, down to the floor.
  double prev = g.tolerance(o);
  for (int i = 0; i < 40; ++i) {
    const double t = frameMs(g.tolerance(o), 2.0, 20.0);
    EXPECT_LE(t, 50.0);
    g.update(o, t);
    EXPECT_LE(g.tolerance(o), prev);
    EXPECT_GE(g.tolerance(o), prev * fv::ToleranceGovernor::kRefineStep * 0.999);
    prev = g.tolerance(o);
  }
  EXPECT_EQ(g.tolerance(o), 1.0);
}

TEST(ToleranceGovernor, HoldsInsideTheDeadBand) {
  fv::ToleranceGovernor g;
  const fv::GovernorOptions o = budget(100.0);
  g.update(o, 400.0);
  const double t = g.tolerance(o);
  EXPECT_DOUBLE_EQ(t, 2.0);
  for (double ms : {61.0, 99.0, 75.0, 100.0}) {
    g.update(o, ms);
    EXPECT_EQ(g.tolerance(o), t) << ms;
  }
}

TEST(ToleranceGovernor, AFixedCostOverBudgetEndsAtTheCeiling) {
  // The frame costs more than the budget whatever the cut (say, a huge screen):
  // the governor goes to its ceiling and stays, it does not run away.
  // (Now and then it tries a finer step, in case the cost has a minimum inside.)
  fv::ToleranceGovernor g;
  const fv::GovernorOptions o = budget(10.0, 1.0, 6.0);
  int atCeiling = 0;
  for (int i = 0; i < 100; ++i) {
    atCeiling += i >= 10 && g.tolerance(o) == 6.0;
    g.update(o, frameMs(g.tolerance(o), 30.0, 100.0));
  }
  EXPECT_GE(atCeiling, 70);
  EXPECT_GE(g.tolerance(o), 4.8);
}

TEST(ToleranceGovernor, TheLookAheadJumpsAPlateauAndHoldsWhereNothingSaves) {
  // A cut of 1000 leaves of 8000 triangles whose parents' voxels project to 2.5 px
  // (2000 voxels each, two children): any tolerance under 2.5 px costs the same.
  std::vector<fv::CoarserCut> leaves(1000, fv::CoarserCut{2.5f, 8000.0f - 1000.0f});
  const double prims = 8e6;
  fv::ToleranceGovernor g;
  const fv::GovernorOptions o = budget(100.0, 1.0, 8.0);
  g.update(o, 400.0, prims, &leaves);
  // Over budget 4x: the parents must stand in (saving 7/8 of the primitives), so the
  // tolerance goes just past 2.5 px in one step, not to sqrt(4) = 2 px (which buys nothing).
  EXPECT_NEAR(g.tolerance(o), 2.5 * fv::ToleranceGovernor::kCrossing, 1e-6);
  // Seen close up the parents project to 20 px, beyond the ceiling: coarsening would
  // buy nothing, so the tolerance stays at the floor however far over budget.
  fv::ToleranceGovernor h;
  std::vector<fv::CoarserCut> close(1000, fv::CoarserCut{20.0f, 7000.0f});
  for (int i = 0; i < 10; ++i) h.update(o, 300.0, prims, &close);
  EXPECT_EQ(h.tolerance(o), 1.0);
  // Savings spread over many tolerances: the smallest that saves enough is taken.
  std::vector<fv::CoarserCut> spread;
  for (int i = 0; i < 100; ++i) spread.push_back({static_cast<float>(1.1 + 0.02 * i), 1000.0f});
  fv::ToleranceGovernor k;
  k.update(o, 200.0, 100000.0, &spread);  // save half: 50 entries
  EXPECT_NEAR(k.tolerance(o), (1.1 + 0.02 * 49) * fv::ToleranceGovernor::kCrossing, 1e-5);
  // At most kLookaheadStep coarser in a frame: a saving farther away is reached in two.
  fv::ToleranceGovernor m;
  const fv::GovernorOptions wide = budget(100.0, 1.0, 16.0);
  std::vector<fv::CoarserCut> far(10, fv::CoarserCut{6.0f, 1e6f});
  m.update(wide, 1000.0, 1e7, &far);
  EXPECT_EQ(m.tolerance(wide), fv::ToleranceGovernor::kLookaheadStep);
  m.update(wide, 900.0, 1e7, &far);
  EXPECT_NEAR(m.tolerance(wide), 6.0 * fv::ToleranceGovernor::kCrossing, 1e-6);
}

TEST(ToleranceGovernor, StopsCoarseningWhereItStopsPaying) {
  // Frame time U-shaped in the tolerance (primitives fall as 1/t^2, splat area cost
  // rises; no look-ahead): the cheapest frame is at t = 20^(1/4) = 2.11 px, 89.4 ms. A budget of 50 ms
  // cannot be met; the governor must stay near the minimum, not run to its ceiling
  // (8 px: 643 ms).
  const auto cost = [](double t) { return 200.0 / (t * t) + 10.0 * t * t; };
  fv::ToleranceGovernor g;
  const fv::GovernorOptions o = budget(50.0, 1.0, 8.0);
  double worst = 0.0, sum = 0.0;
  for (int i = 0; i < 200; ++i) {
    const double t = g.tolerance(o);
    const double ms = cost(t);
    if (i >= 5) worst = std::max(worst, ms), sum += ms;
    g.update(o, ms, 1e6 / (t * t));
  }
  EXPECT_LT(worst, 1.5 * 89.4);  // the finer tries that are taken back
  EXPECT_LT(sum / 195.0, 1.1 * 89.4);
  EXPECT_LT(g.tolerance(o), 3.0);
}

TEST(ToleranceGovernor, MoreTimeWithMorePrimitivesIsTheViewNotTheTolerance) {
  // A fly-in: primitives and time grow 10% a frame whatever the tolerance does. The
  // coarsenings must not be taken back as useless (the primitives did not fall).
  fv::ToleranceGovernor g;
  const fv::GovernorOptions o = budget(100.0, 1.0, 8.0);
  double load = 1.0;
  for (int i = 0; i < 12; ++i, load *= 1.1) {
    const double t = g.tolerance(o);
    g.update(o, 120.0 * load / (t * t), 1e6 * load / (t * t));
  }
  // Kept up with the load: the last frame (1.1^11 = 2.85 times the load, 342 ms at
  // 1 px) is within budget at sqrt(3.42) = 1.85 px.
  EXPECT_GT(g.tolerance(o), 1.84);
}

TEST(ToleranceGovernor, PastTheCostsMinimumItRefinesToGetFaster) {
  // The U-shaped cost again, now with a budget it can meet (120 ms; the minimum is
  // 89.4 ms at 2.11 px), starting coarse at 4 px (172 ms: over budget, and coarser is
  // slower still). Coarsening is tried, found useless and capped; the finer steps
  // that follow pay, and it settles within budget.
  const auto cost = [](double t) { return 200.0 / (t * t) + 10.0 * t * t; };
  fv::ToleranceGovernor g;
  const fv::GovernorOptions o = budget(120.0, 1.0, 8.0);
  for (int i = 0; i < 3; ++i) g.update(o, 1e6 / std::pow(g.tolerance(o), 2.0), 1.0);  // a heavy view: to 4 px and beyond
  ASSERT_GE(g.tolerance(o), 4.0);
  int over = 0;
  for (int i = 0; i < 150; ++i) {
    const double t = g.tolerance(o), ms = cost(t);
    if (i >= 60) over += ms > 121.0;
    g.update(o, ms, 1e6 / (t * t));
  }
  // The finer tries within the band (one every kCapFrames) are over budget for a few
  // frames each while the sqrt law closes in again: 90 frames, at most 3 tries.
  EXPECT_LE(over, 15);
  // Where it settles is the finest tolerance within budget: past the minimum, on
  // the fine side (cost 120 ms at 1.41 px).
  EXPECT_LT(cost(g.tolerance(o)), 121.0);
  EXPECT_LT(g.tolerance(o), 2.11);
}

TEST(ToleranceGovernor, NewBoundsStartAfresh) {
  // The +/- keys move the floor: the step that makes is not a coarsening of the
  // governor's to be judged. Light frames at the 1 px floor, then the floor goes to
  // 1.25 px as the view gets heavy (fewer primitives, far more time): judged as a
  // useless coarsening it would cap the tolerance at the old floor, pinning it at
  // 1.25 px however far over budget.
  fv::ToleranceGovernor g;
  fv::GovernorOptions o = budget(100.0, 1.0, 8.0);
  for (int i = 0; i < 5; ++i) g.update(o, 50.0, 1e6);
  ASSERT_EQ(g.tolerance(o), 1.0);
  o.floorPx = 1.25;
  g.update(o, 300.0, 0.64e6);
  EXPECT_GT(g.tolerance(o), 2.0);  // sqrt(3) coarser than the new floor
}

TEST(ToleranceGovernor, ACapLearntOnALighterViewIsDroppedWhenTheViewGrows) {
  // A cut streaming in: while it is small the frame is all fixed cost, so coarsening
  // buys nothing and is undone and capped. Once the whole cut has arrived (8x the
  // primitives, time in proportion to them) coarsening pays, and must not wait out
  // the cap (kCapFrames frames) learnt on the light view; a view that grew less than
  // kLoadChanged keeps it.
  fv::ToleranceGovernor g;
  const fv::GovernorOptions o = budget(1.0, 1.0, 4.0);
  // Primitives go as load / t^2; the time is 2 ms fixed plus msPerLoad per unit of them.
  const auto run = [&](double load, double msPerLoad, int frames) {
    double coarsest = 0.0;
    for (int i = 0; i < frames; ++i) {
      const double t = g.tolerance(o);
      g.update(o, 2.0 + msPerLoad * load / (t * t), load * 1000.0 / (t * t));
      coarsest = std::max(coarsest, g.tolerance(o));
    }
    return coarsest;
  };
  run(1.0, 0.0, 2);  // over budget: coarser; no faster there: undone, capped at the floor
  ASSERT_EQ(g.tolerance(o), 1.0);
  // The light view, and one grown 1.5x, stay capped: no more useless coarsenings.
  EXPECT_EQ(run(1.0, 0.0, 8), 1.0);
  EXPECT_EQ(run(1.5, 0.0, 8), 1.0);
  // 8x: the cap goes, and coarsening pays.
  EXPECT_GT(run(8.0, 1.0, 4), 1.5);
}

TEST(ToleranceGovernor, AFinerStepWhoseCutHasNotArrivedIsNotTakenForFaster) {
  // Three times over budget at the ceiling, a finer step is tried. Its children are
  // still streaming, so it draws the same primitives, and the camera happens to make
  // the frame 5% faster: that is no sign of being past the cost's minimum, and the
  // tolerance must go back up, not keep refining (the fly-in once fell from 4 to 2 px
  // this way, at 420 ms a frame against a 120 ms budget).
  fv::ToleranceGovernor g;
  const fv::GovernorOptions o = budget(100.0, 1.0, 4.0);
  for (int i = 0; i < 3; ++i) g.update(o, 1e6 / std::pow(g.tolerance(o), 2.0), 1.0);  // a heavy view: to the ceiling
  ASSERT_EQ(g.tolerance(o), 4.0);
  double ms = 300.0, lowest = 4.0;
  for (int i = 0; i < 40; ++i) {
    g.update(o, ms, 1e6);  // the same primitives whatever the tolerance
    ms *= 0.95 + 0.1 * (i % 2);  // 5% faster, then 5% slower
    lowest = std::min(lowest, g.tolerance(o));
  }
  EXPECT_GE(lowest, 4.0 * fv::ToleranceGovernor::kRefineStep * 0.999);  // one probe, no run of them
  EXPECT_EQ(g.tolerance(o), 4.0);
}
