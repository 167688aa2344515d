#pragma once
// One frame, in the order of paper §5: collect arrived nodes into the RAM cache,
// refine and draw (or redraw a frozen cut), resolve, then issue fetches within the
// estimated I/O budget. Owns the scene, caches, refiner and renderer; used by the
// window, the headless bench mode and the benchmarks alike.

#include <fv/cache/NodeStore.h>
#include <fv/refine/Refiner.h>
#include <fv/refine/ToleranceGovernor.h>
#include <fv/render/ForestRenderer.h>
#include <fv/render/RenderTarget.h>
#include <fv/scene/Scene.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace fv {

struct DriverOptions {
  double tolerancePx = 1.0;          // 0: every leaf (full resolution)
  // Hold frames to about this time by coarsening the tolerance up to maxTolerancePx
  // (never finer than tolerancePx); 0: a fixed tolerance. See ToleranceGovernor.
  double frameBudgetMs = 0.0;
  double maxTolerancePx = GovernorOptions{}.ceilingPx;
  bool occlusionCulling = true;
  int prefetchLevels = RefineOptions{}.prefetchLevels;  // Refiner::prefetchBelow; 0: off
  bool frozen = false;               // keep the last cut, draw it from the new camera
  std::uint64_t ramBudgetBytes = 1024ull << 20;
  double targetFps = 30.0;           // the shortest frame the I/O budget plans for
  int ioWorkers = 2;
  // With a forest over HTTP in the scene, at least this many: on a link with latency
  // a worker mostly waits for its answer, and requests in flight are what brings
  // nodes in (a 20 ms, 100 Mbit/s link: 195 of 301 fly-in frames over the tolerance
  // with 2, 126 with 8; README, "Forests over HTTP").
  int remoteIoWorkers = 8;
  RendererOptions renderer;
};

struct FrameStats {
  std::uint64_t frame = 0;
  double ms = 0.0;
  double tolerancePx = 0.0;  // the tolerance the frame was refined at (the governor's, when on)
  RefineStats refine;
  RendererFrameStats render;
  NodeStoreFrameStats store;
  std::uint64_t ramBytes = 0, gpuBytes = 0, pendingFetches = 0, rssBytes = 0, badNodes = 0;
  std::uint64_t gpuAllocatedBytes = 0;  // GL buffer pages of the GPU cache, used or not
  double ramHitRate = 1.0;
  // Leaf triangles and voxels of class k (0 K1a, 1 K1b, 2 K2) drawn: the cut's, less
  // those in clusters found hidden and (triangles) those leaf levels left out.
  std::uint64_t trianglesDrawn() const {
    return refine.prims[3] - std::min(refine.prims[3], render.culledTriangles + render.lodSkippedTriangles);
  }
  std::uint64_t voxelsDrawn(int k) const { return refine.prims[k] - std::min(refine.prims[k], render.culledVoxels[k]); }
  std::uint64_t cutPrimitives() const { return refine.prims[0] + refine.prims[1] + refine.prims[2] + refine.prims[3]; }
  std::uint64_t voxelsDrawn() const { return voxelsDrawn(0) + voxelsDrawn(1) + voxelsDrawn(2); }
  // Primitives drawn (what stats.csv's prims_* columns add up to).
  std::uint64_t primitives() const { return voxelsDrawn() + trianglesDrawn(); }
  // Nodes in flight, arriving or just asked for: the cut may still change.
  bool streaming() const { return pendingFetches > 0 || store.arrived > 0 || store.issued.issued > 0; }
  // Nothing streaming, no upload put off to a later frame, no read that failed: the
  // next frame draws the same cut. A GPU cache too small for the cut refuses the
  // same uploads every frame, and reads nothing for them (FrameDriver::frame): that
  // is settled too.
  bool settled() const { return !streaming() && render.deferredUploads == 0 && store.failed == 0; }
};

// The stats.csv header and one row (the headless mode's contract; more columns
// may follow the required ones).
std::string statsCsvHeader();
std::string statsCsvRow(const FrameStats& s);

class FrameDriver {
 public:
  // Needs a current GL 4.5 context.
  explicit FrameDriver(const DriverOptions& options, NodeStore::Log log = {});
  ~FrameDriver();

  Scene& scene() { return mScene; }
  ForestLibrary& library() { return mLibrary; }
  DriverOptions& options() { return mOptions; }
  NodeStore& store() { return *mStore; }
  ForestRenderer& renderer() { return *mRenderer; }

  // Renders one frame of `view` into `target` and waits for the GPU (the time is
  // the whole frame's).
  FrameStats frame(const View& view, RenderTarget& target);
  // What the next frame would change without input: the tolerance the frame budget
  // asks for next (the frame's own when it holds), and when a node a server failed
  // may be asked for again (+inf: none waits). The window goes still on neither.
  double nextTolerance() const;
  double nextRetrySeconds() const;
  // Renders `view` until the cut stops changing (FrameStats::settled three frames
  // in a row); or until
  // `stop` is set (Ctrl-C). At most `maxFrames` frames, not counting those that
  // only waited for reads in flight, of which there are at most
  // kSettleWaitSeconds' worth.
  static constexpr double kSettleWaitSeconds = 60.0;
  FrameStats settle(const View& view, RenderTarget& target, int maxFrames = 400,
                    const std::atomic<bool>* stop = nullptr);

 private:
  GovernorOptions governorOptions() const;
  // Whether a frame refines the cut (not frozen, or a frozen cut being made again).
  bool refinesCut() const;

  DriverOptions mOptions;
  NodeStore::Log mLog;  // the node store's too
  Scene mScene;
  ForestLibrary mLibrary;
  std::unique_ptr<NodeStore> mStore;
  std::unique_ptr<ForestRenderer> mRenderer;
  Refiner mRefiner;
  ToleranceGovernor mGovernor;
  std::vector<DrawItem> mFrozen;
  double mFrozenTolerance = 0.0;  // the tolerance the frozen cut was refined at
  RefineStats mFrozenCut;         // and its figures when refined (primitives, projected voxel sizes)
  std::vector<RenderInstance> mInstances;
  std::uint64_t mFrame = 0;
  double mLastIssueSeconds = 0.0;  // wallSeconds() of the last fetch issue
  // A frozen cut the caches lost is refined again for up to this many frames, until
  // its cut settles, then frozen again.
  static constexpr int kRemakeFrames = 60;
  int mRemakeFrames = 0;
  // Speculative prefetch pauses this many frames after one where a cache was full.
  static constexpr std::uint64_t kPrefetchPause = 30;
  std::uint64_t mPrefetchPausedUntil = 0;
};

}  // namespace fv
