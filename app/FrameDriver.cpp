#include "FrameDriver.h"

#include <fv/core/ProcessStats.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

namespace fv {

std::string statsCsvHeader() {
  return "frame,ms,nodes_visited,nodes_drawn,culled_frustum,culled_occlusion,prims_k1a,prims_k1b,prims_k2,prims_tri,"
         "avg_proj_px,max_proj_px,ram_bytes,gpu_bytes,ram_hit_rate,gpu_hit_rate,bytes_fetched,pending_fetches,rss_bytes,"
         "uploads,uploaded_bytes,splat_flushes,box_queries,draw_queries,fetch_requests,fetch_issued,fetch_dropped,bad_nodes,gpu_allocated_bytes,tolerance_px,point_nodes,"
         "tri_culled_clusters,late_clusters,tested_clusters,vox_culled_clusters,cluster_miss_rate,cluster_test_ms,"
         "lod_leaves,tri_lod_skipped,query_flushes,whole_nodes,prims_whole,predicted_nodes,ram_no_room,uploads_refused,prefetch_requests";
}

std::string statsCsvRow(const FrameStats& s) {
  char b[2048];  // 46 columns of at most 20 digits and a comma each
  const RefineStats& r = s.refine;
  std::snprintf(b, sizeof b,
                "%llu,%.3f,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%.4f,%.4f,%llu,%llu,%.4f,%.4f,%llu,%llu,%llu,%llu,%llu,"
                "%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%.6g,%llu,%llu,%llu,%llu,%llu,%.4f,%.3f,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu",
                (unsigned long long)s.frame, s.ms, (unsigned long long)r.visited, (unsigned long long)r.drawn,
                (unsigned long long)r.culledFrustum, (unsigned long long)r.culledOcclusion, (unsigned long long)s.voxelsDrawn(0),
                (unsigned long long)s.voxelsDrawn(1), (unsigned long long)s.voxelsDrawn(2), (unsigned long long)s.trianglesDrawn(),
                r.averageVoxelPx(), r.maxVoxelPx, (unsigned long long)s.ramBytes, (unsigned long long)s.gpuBytes,
                s.ramHitRate, s.render.gpu.hitRate(), (unsigned long long)s.store.bytesArrived,
                (unsigned long long)s.pendingFetches, (unsigned long long)s.rssBytes, (unsigned long long)s.render.uploads,
                (unsigned long long)s.render.uploadedBytes, (unsigned long long)s.render.splatFlushes,
                (unsigned long long)r.boxQueries, (unsigned long long)r.drawQueries, (unsigned long long)r.fetchRequests,
                (unsigned long long)s.store.issued.issued, (unsigned long long)s.store.issued.dropped,
                (unsigned long long)s.badNodes, (unsigned long long)s.gpuAllocatedBytes, s.tolerancePx,
                (unsigned long long)s.render.pointNodes, (unsigned long long)s.render.culledTriangles,
                (unsigned long long)s.render.lateClusters, (unsigned long long)s.render.testedClusters,
                (unsigned long long)(s.render.culledVoxels[0] + s.render.culledVoxels[1] + s.render.culledVoxels[2]),
                s.render.clusterMissRate, s.render.clusterTestMs, (unsigned long long)s.render.lodLeaves,
                (unsigned long long)s.render.lodSkippedTriangles, (unsigned long long)s.render.queryFlushes,
                (unsigned long long)s.render.wholeNodes, (unsigned long long)s.render.wholePrimitives, (unsigned long long)s.render.predictedNodes,
                (unsigned long long)s.store.noRoom, (unsigned long long)s.render.refusedUploads,
                (unsigned long long)r.prefetchRequests);
  return b;
}

FrameDriver::FrameDriver(const DriverOptions& options, NodeStore::Log log) : mOptions(options), mLog(log) {
  NodeStoreOptions so;
  so.ramBudgetBytes = options.ramBudgetBytes;
  so.ioWorkers = options.ioWorkers;
  mStore = std::make_unique<NodeStore>(so, std::move(log));
  mRenderer = std::make_unique<ForestRenderer>(*mStore, options.renderer);
}

FrameDriver::~FrameDriver() = default;

bool FrameDriver::refinesCut() const { return !(mOptions.frozen && !mFrozen.empty()) || mRemakeFrames > 0; }

double FrameDriver::nextTolerance() const { return refinesCut() ? mGovernor.tolerance(governorOptions()) : mFrozenTolerance; }

double FrameDriver::nextRetrySeconds() const { return mStore->nextRetrySeconds(); }

GovernorOptions FrameDriver::governorOptions() const {
  GovernorOptions g;
  g.budgetMs = mOptions.frameBudgetMs;
  g.floorPx = mOptions.tolerancePx;
  g.ceilingPx = mOptions.maxTolerancePx;
  return g;
}

FrameStats FrameDriver::frame(const View& view, RenderTarget& target) {
  const double t0 = wallSeconds();
  FrameStats s;
  s.frame = mFrame++;
  mStore->ram().setBudget(mOptions.ramBudgetBytes);
  mRenderer->options() = mOptions.renderer;
  s.store = mStore->collect();
  mStore->ram().takeStats();

  propagateTransforms(mScene);
  mInstances = gatherInstances(mScene);
  if (mStore->fetch().workers() < mOptions.remoteIoWorkers)
    for (const RenderInstance& i : mInstances)
      if (i.forest->source().remote()) {
        mStore->fetch().addWorkers(mOptions.remoteIoWorkers - mStore->fetch().workers());
        break;
      }
  glm::dvec3 lo, hi;
  sceneBounds(mInstances, &lo, &hi);
  const double radius = boxRadius(lo, hi);
  const FrameCamera camera = FrameCamera::from(view);
  // Reversed-Z float depth is precise at any distance; the near plane only has to
  // stay ahead of the eye.
  mRenderer->beginFrame(target, camera, mInstances, radius * 1e-6);
  if (!mOptions.frozen) mRemakeFrames = 0;
  const bool refined = refinesCut();
  s.tolerancePx = refined ? mGovernor.tolerance(governorOptions()) : mFrozenTolerance;
  if (!refined) {
    // A frozen cut the caches no longer hold (budgets cut under it) is made again
    // from this camera, rather than drawn with holes or not at all: refined until the
    // cut settles (at most kRemakeFrames), then frozen (frozen at once it would be
    // whatever the emptied caches held: the roots).
    const std::size_t missing = mRenderer->drawItems(mFrozen);
    s.refine.drawn = mFrozen.size() - missing;
    if (missing > 0) {
      mFrozen.clear();
      mRemakeFrames = kRemakeFrames;
    }
    // What drawItems drew, as refined (its voxels' projected sizes then).
    std::copy(std::begin(mFrozenCut.prims), std::end(mFrozenCut.prims), s.refine.prims);
    s.refine.voxelPxSum = mFrozenCut.voxelPxSum;
    s.refine.maxVoxelPx = mFrozenCut.maxVoxelPx;
  } else {
    RefineOptions ro;
    ro.tolerancePx = s.tolerancePx;
    ro.occlusionCulling = mOptions.occlusionCulling;
    // No speculation while a cache is full: a speculative read would be thrown away,
    // or push out one made earlier, and be made again a few frames later (a still
    // view with an 8 MB GPU cache read 7 MB a frame for nothing).
    ro.prefetchLevels = s.frame < mPrefetchPausedUntil ? 0 : mOptions.prefetchLevels;
    ro.lookahead = mOptions.frameBudgetMs > 0.0;
    s.refine = mRefiner.refine(mInstances, camera, ro, *mRenderer);
    mFrozen = mRefiner.lastDrawn();
    mFrozenTolerance = s.tolerancePx;
    mFrozenCut = s.refine;
  }
  s.render = mRenderer->endFrame();
  if (s.store.noRoom > 0 || s.render.noRoomUploads > 0) mPrefetchPausedUntil = s.frame + kPrefetchPause;
  target.resolve();
  glFinish();

  // The I/O budget: what the workers get through before the next issue, which comes
  // a frame later: the last interval between issues, at least a frame at the target
  // rate and at most a quarter second (older requests are stale: the camera moved).
  // One target-rate frame, as before, starved the workers whenever frames ran long:
  // a cold fly-in's 300 ms frames fetched 2 MB each, and its voxels stayed over the
  // tolerance for 90 frames instead of 50.
  const double now = wallSeconds();
  const double interval = std::clamp(now - mLastIssueSeconds, 1.0 / mOptions.targetFps, 0.25);
  mLastIssueSeconds = now;
  const std::uint64_t budget = std::clamp<std::uint64_t>(mStore->fetch().budgetFor(interval), 2'000'000, 512'000'000);
  // A node the cut wanted was in RAM already and the GPU cache had no room for it
  // (the last two frames' nodes fill it, LruCache.h): a node read now cannot be drawn
  // before the view moves on either. Into free RAM it is read ahead for then; where
  // it would push an earlier read out of RAM, to be read again a few frames later, it
  // is not read (a still view with 16 MB RAM and 24 MB GPU caches read a small node
  // every frame, and its window never went still; holding every read stalled a
  // fly-in's reads into a mostly empty RAM cache for 20 frames). Reads go on as
  // before from the first frame whose uploads fit.
  s.store.issued = mStore->issue(budget, s.render.noRoomUploads == 0);

  s.ramBytes = mStore->ram().bytes();
  s.gpuBytes = mRenderer->gpuCache().bytes();
  s.gpuAllocatedBytes = mRenderer->gpuAllocatedBytes();
  s.ramHitRate = mStore->ram().takeStats().hitRate();
  s.pendingFetches = mStore->fetch().inFlight();
  s.badNodes = mStore->badCount();
  s.rssBytes = currentRssBytes();
  s.ms = (wallSeconds() - t0) * 1000.0;
  // A frozen cut is not refined, so its time says nothing about the tolerance.
  // The cut's primitives, not those drawn: the look-ahead's savings are counted in
  // the cut's terms (node records), and what cluster culling leaves out varies with
  // the view, not with the tolerance. What leaf levels leave out does grow with the
  // tolerance, so the model counts a coarsening's saving on a leaf drawn at a coarser
  // level in its full triangles, more than the frame saves: where that is short, the
  // next frames take another step.
  if (mRemakeFrames > 0 && refined) mRemakeFrames = s.streaming() ? mRemakeFrames - 1 : 0;
  if (refined) mGovernor.update(governorOptions(), s.ms, double(s.cutPrimitives()), &mRefiner.lastCoarser());
  else mGovernor.forget();  // the camera moved on while the cut stood still
  return s;
}

FrameStats FrameDriver::settle(const View& view, RenderTarget& target, int maxFrames, const std::atomic<bool>* stop) {
  FrameStats s;
  int quiet = 0;
  // A frame that only waited for reads in flight (a server's round trips) settled
  // nothing: it counts against a time limit instead, or a forest over HTTP would run
  // out of frames before its first nodes came.
  const double waitUntil = wallSeconds() + kSettleWaitSeconds;
  double waitingSince = -1.0;
  int waits = 0;
  bool said = false;
  for (int i = 0; i < maxFrames && quiet < 3 && !(stop && stop->load());) {
    s = frame(view, target);
    quiet = s.settled() ? quiet + 1 : 0;
    if (s.pendingFetches > 0 && s.store.arrived == 0 && s.store.issued.issued == 0 && wallSeconds() < waitUntil) {
      // Nothing changes until a read comes: the redraws back off to 50 ms apart (a
      // stalled server's read kept both cores drawing the same frame for 60 s).
      if (waitingSince < 0.0) waitingSince = wallSeconds();
      if (!said && wallSeconds() - waitingSince > 5.0 && mLog) {
        mLog("still waiting for " + std::to_string(s.pendingFetches) + " reads (a slow server?): the frame is written once they " +
             "come, or within " + std::to_string(int(kSettleWaitSeconds)) + " s of the first frame with what has come");
        said = true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(std::min(50, 2 << std::min(waits++, 5))));
      continue;
    }
    waitingSince = -1.0;
    waits = 0;
    ++i;
  }
  return s;
}

}  // namespace fv
