// The renderer end to end under a (virtual) X display: forests built here, frames
// rendered by the same FrameDriver as the farvoxels executable, compared as images.

#include "../support/GlTestWindow.h"
#include "../support/HttpTestServer.h"
#include "../support/PlyFixture.h"
#include "../support/TestUtil.h"

#include <FrameDriver.h>

#include <fv/build/ForestBuilder.h>
#include <fv/format/ForestFiles.h>
#include <fv/image/Image.h>
#include <fv/image/ImageMetrics.h>
#include <fv/cache/NodeStore.h>
#include <fv/render/ForestRenderer.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <thread>
#include <set>
#include <sstream>
#include <memory>

namespace fs = std::filesystem;
using fv::test::runTool;

namespace {

fs::path buildForest(const fv::test::ScratchDir& d, const std::string& name, const std::vector<std::string>& gen,
                     std::uint32_t leafTris = 512, std::uint32_t voxels = 2048) {
  const auto ply = d / (name + ".ply");
  std::vector<std::string> args = gen;
  args.insert(args.end(), {"-o", ply.string(), "-q"});
  EXPECT_EQ(runTool("fv-gen", args).status, 0);
  fv::ForestBuildOptions o;
  o.params.leafTris = leafTris;
  o.params.voxels = voxels;
  o.params.rays = 16384;
  const fs::path out = d / (name + ".fvf");
  fv::buildForest({ply}, out, o);
  return out;
}

// stats.csv as a table: its header's column names and each row's cells.
struct StatsTable {
  std::vector<std::string> names;
  std::vector<std::vector<std::string>> rows;
  std::size_t column(const std::string& n) const { return std::size_t(std::find(names.begin(), names.end(), n) - names.begin()); }
};

StatsTable parseStats(const std::string& csv) {
  const auto cells = [](const std::string& line) {
    std::vector<std::string> v;
    for (std::istringstream in(line); std::getline(in, v.emplace_back(), ',');) {}
    v.pop_back();  // the failed read after the last cell
    return v;
  };
  StatsTable t;
  std::istringstream lines(csv);
  std::string line;
  if (std::getline(lines, line)) t.names = cells(line);
  while (std::getline(lines, line)) t.rows.push_back(cells(line));
  return t;
}

fv::FrameStats settle(fv::FrameDriver& driver, const fv::View& view, fv::RenderTarget& target) {
  return driver.settle(view, target);
}

// Opens the forest as the driver's one instance at the origin; its world bounds.
void openForest(fv::FrameDriver& driver, const fs::path& forest, glm::dvec3* lo, glm::dvec3* hi) {
  fv::addForest(driver.scene(), driver.library(), forest.string());
  fv::propagateTransforms(driver.scene());
  fv::sceneBounds(driver.scene(), lo, hi);
}

fv::DriverOptions options(double tolerance) {
  fv::DriverOptions o;
  o.tolerancePx = tolerance;
  o.ramBudgetBytes = 256ull << 20;
  o.renderer.gpuBudgetBytes = 256ull << 20;
  return o;
}

struct Frame {
  fv::FrameStats stats;
  fv::Image image;
};

// A fresh driver with `o` on the forest alone, settled at the framing view from
// (azimuth, elevation) at `distance` framing distances, then `extraFrames` more
// frames of it: the last frame's figures and picture.
Frame settledFrame(const fs::path& forest, const fv::DriverOptions& o, fv::RenderTarget& target, double azimuth,
                   double elevation, double distance = 1.0, int extraFrames = 0) {
  fv::FrameDriver driver(o);
  glm::dvec3 lo, hi;
  openForest(driver, forest, &lo, &hi);
  const fv::View v = fv::framingView(lo, hi, azimuth, elevation, target.width(), target.height(), 50, distance);
  Frame f{settle(driver, v, target), {}};
  for (int i = 0; i < extraFrames; ++i) f.stats = driver.frame(v, target);
  f.image = target.readColor();
  return f;
}

// The same view (azimuth 30, elevation 20), settled in a fresh driver once per
// variant: vary(k, options) sets variant k's options.
template <std::size_t N, typename Vary>
std::array<Frame, N> settledVariants(const fs::path& forest, fv::RenderTarget& target, Vary vary, double distance,
                                     int extraFrames) {
  std::array<Frame, N> f;
  for (std::size_t k = 0; k < N; ++k) {
    fv::DriverOptions o = options(1.0);
    vary(k, o);
    f[k] = settledFrame(forest, o, target, 30, 20, distance, extraFrames);
  }
  return f;
}

}  // namespace

TEST(Render, ToleranceOneAgreesWithFullResolution) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "150000"});
  fv::RenderTarget target(512, 384);
  fv::Image images[2];
  fv::FrameStats stats[2];
  const double tolerance[2] = {1.0, 1e-9};
  for (int k = 0; k < 2; ++k) {
    Frame f = settledFrame(forest, options(tolerance[k]), target, 30, 20, 2.5);
    stats[k] = f.stats;
    images[k] = std::move(f.image);
  }
  const auto& lod = stats[0].refine;
  EXPECT_GT(lod.prims[0] + lod.prims[1] + lod.prims[2], 1000u) << "the cut must use voxels";
  EXPECT_EQ(stats[1].refine.prims[0] + stats[1].refine.prims[1] + stats[1].refine.prims[2], 0u);
  EXPECT_LE(lod.averageVoxelPx(), 1.0);
  const fv::ImageError e = fv::compareImages(images[0], images[1]);
  std::printf("tolerance 1 vs full resolution: PSNR %.2f dB, SSIM %.4f, coverage error %.4f, %llu voxels\n", e.psnr, e.ssim,
              e.coverageError, static_cast<unsigned long long>(lod.prims[0] + lod.prims[1] + lod.prims[2]));
  // At 1 px the voxel cut differs from the triangles only in sub-pixel detail and at
  // silhouettes; measured 33-35 dB on this model. Below 28 dB something is wrong
  // (a misplaced, mis-shaded or missing node shows as a block of error).
  EXPECT_GT(e.psnr, 28.0);
  EXPECT_GT(e.ssim, 0.90);
  EXPECT_LT(e.coverageError, 0.03);
}

// The GPU cache's pages made by a worker on a shared context (as the executables do)
// hold the same nodes: the settled frame is the same picture. Without occlusion
// culling, whose cut depends on the frames before (which queries came back when), so
// that the settled cut is the same whatever the timing.
TEST(Render, PagesMadeByTheWorkerDrawTheSame) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "scan", {"scan", "--triangles", "60000"});
  fv::RenderTarget target(256, 192);
  fv::DriverOptions o = options(1.0);
  o.occlusionCulling = false;
  const Frame here = settledFrame(forest, o, target, 30, 20);
  o.renderer.pageContext = fv::test::glTestWindow()->sharedContext();
  ASSERT_NE(o.renderer.pageContext, nullptr);
  const Frame worker = settledFrame(forest, o, target, 30, 20);
  EXPECT_GT(worker.stats.refine.prims[0] + worker.stats.refine.prims[3], 1000u);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(worker.stats.refine.prims[k], here.stats.refine.prims[k]) << "class " << k;
  EXPECT_GT(fv::compareImages(here.image, worker.image).psnr, 60.0);
}

// Compute splats are resolved in batches, so occlusion queries must wait for them and
// the splat pass must report which nodes came out in front: on the isosurface (many
// layers), a steady view culls nodes behind splats, and the picture stays the same.
TEST(Render, OcclusionCullingWorksBehindComputeSplats) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "150000"}, 128);
  // Mirrored too: its box queries cull back faces by the mirrored winding.
  fv::test::writeFile(d / "mirror.json", R"({"instances": [{"forest": "iso.fvf", "scale": -1}]})");
  const auto bounds = fv::Forest::openLocal(forest.string());
  const glm::dvec3 lo = bounds->manifest().boundsMin, hi = bounds->manifest().boundsMax;
  fv::RenderTarget target(512, 384);
  for (bool mirrored : {false, true}) {
    fv::Image images[2];
    fv::FrameStats stats[2];
    for (int k = 0; k < 2; ++k) {
      fv::DriverOptions o = options(1.0);
      o.occlusionCulling = k == 0;
      if (!mirrored) {
        Frame f = settledFrame(forest, o, target, 30, 20, 1.5, 3);  // hidden last frame: asked first
        stats[k] = f.stats;
        images[k] = std::move(f.image);
        continue;
      }
      fv::FrameDriver driver(o);
      fv::loadScene(d / "mirror.json", driver.scene(), driver.library());
      const fv::View v = fv::framingView(-hi, -lo, 30, 20, target.width(), target.height(), 50, 1.5);
      stats[k] = settle(driver, v, target);
      for (int i = 0; i < 3; ++i) stats[k] = driver.frame(v, target);
      images[k] = target.readColor();
    }
    const auto& on = stats[0].refine;
    const auto& off = stats[1].refine;
    const auto voxels = [](const fv::RefineStats& s) { return s.prims[0] + s.prims[1] + s.prims[2]; };
    std::printf("occlusion culling%s: %llu of %llu voxels drawn, %llu nodes culled\n", mirrored ? " (mirrored)" : "",
                (unsigned long long)voxels(on), (unsigned long long)voxels(off), (unsigned long long)on.culledOcclusion);
    EXPECT_GT(voxels(off), 1000u) << "the cut must use voxels";
    EXPECT_GT(on.culledOcclusion, 0u) << mirrored;
    EXPECT_LT(voxels(on), voxels(off)) << mirrored;
    const fv::ImageError e = fv::compareImages(images[0], images[1]);
    std::printf("with and without: PSNR %.2f dB, coverage error %.4f\n", e.psnr, e.coverageError);
    // Culling only drops what is hidden; the batches of splats resolve in a different
    // order, which moves a few averaged edge pixels by a level or two.
    EXPECT_GT(e.psnr, 40.0) << mirrored;
    EXPECT_LT(e.coverageError, 0.002) << mirrored;
  }
}

// A box query draws only the box's front faces when the near plane does not cut it.
// With the depth buffer cleared to one depth (a wall facing the eye) between the
// box's nearest corner and the next nearest, only front faces poke through (every
// back face reaches no nearer than the silhouette, whose corners are farther): the
// box must show. A wall in front of it all hides it. Mirrored too: a mirrored
// instance's faces wind the other way.
TEST(Render, ABoxQueryShowsWhereOnlyItsFrontFacesAreInFront) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const auto forest = fv::Forest::openLocal(buildForest(d, "iso", {"isosurface", "--triangles", "20000"}).string());
  const fv::NodeRecord& root = forest->trees()[0].nodes[0];
  const auto& origin = forest->trees()[0].header.origin;
  fv::RenderTarget target(256, 192);
  fv::NodeStore store;
  fv::ForestRenderer renderer(store, fv::RendererOptions{});
  for (double scale : {1.0, -1.0}) {
    const glm::dmat4 world = glm::dmat4(glm::dmat3(scale));
    const std::vector<fv::RenderInstance> inst = {{fv::Entity{1}, forest, world, {}}};
    glm::dvec3 lo, hi;
    fv::sceneBounds(inst, &lo, &hi);
    const fv::View v = fv::framingView(lo, hi, 30, 20, target.width(), target.height(), 50, 1.0);
    const glm::dvec3 axis = glm::normalize(v.target - v.eye);
    std::vector<double> depth;  // of the root box's corners, along the view axis
    for (int k = 0; k < 8; ++k) {
      const glm::dvec3 c(k & 1 ? root.boundsMax[0] : root.boundsMin[0], k & 2 ? root.boundsMax[1] : root.boundsMin[1],
                         k & 4 ? root.boundsMax[2] : root.boundsMin[2]);
      const glm::dvec3 p = glm::dvec3(world * glm::dvec4(c + glm::dvec3(origin[0], origin[1], origin[2]), 1.0));
      depth.push_back(glm::dot(p - v.eye, axis));
    }
    std::sort(depth.begin(), depth.end());
    ASSERT_GT(depth[1] - depth[0], 0.05 * (depth[7] - depth[0])) << "an oblique view: one nearest corner";
    const double nearPlane = depth[0] * 1e-3;
    for (const auto& [wall, shows] : {std::pair{0.5 * (depth[0] + depth[1]), true}, std::pair{0.9 * depth[0], false}}) {
      renderer.beginFrame(target, fv::FrameCamera::from(v), inst, nearPlane);
      glClearDepth(nearPlane / wall);  // reversed Z: window depth is near / eye depth
      glClear(GL_DEPTH_BUFFER_BIT);
      const std::uint32_t q = renderer.queryBox(inst[0], 0, 0);
      ASSERT_NE(q, 0u);
      EXPECT_EQ(renderer.queryResult(q) > 0, shows) << "scale " << scale << ", wall at depth " << wall;
      renderer.endFrame();
    }
  }
}

// A splat pixel farther than all 8 of its neighbours is a surface behind seen
// through a pinhole of the front one's splats (in the same batch, so the hole fill
// never saw the pixel empty): the resolve gives it the front surface, as a hole.
// Counted in the frame's depth (reversed: window depth is near / eye depth).
TEST(Render, SpecksOfASurfaceBehindTakeTheFrontSurface) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "scan", {"scan", "--triangles", "200000"});
  fv::RenderTarget target(512, 384);
  const auto specks = [&] {
    std::vector<float> z;
    EXPECT_TRUE(target.readDepth(z));
    std::size_t n = 0;
    const int w = target.width(), h = target.height();
    for (int y = 1; y + 1 < h; ++y)
      for (int x = 1; x + 1 < w; ++x) {
        const float c = z[std::size_t(y) * w + x];
        bool speck = c > 0.0f;
        for (int k = 0; k < 9 && speck; ++k)
          if (k != 4) speck = z[std::size_t(y + k / 3 - 1) * w + x + k % 3 - 1] > c * 1.02f;
        n += speck;
      }
    return n;
  };
  for (double tolerance : {2.0, 4.0}) {
    std::size_t count[2];
    fv::Image images[2];
    for (int fill = 0; fill < 2; ++fill) {
      fv::DriverOptions o = options(tolerance);
      o.renderer.fillHoles = fill == 1;
      images[fill] = settledFrame(forest, o, target, 30, 20, 1.0).image;
      count[fill] = specks();
    }
    const fv::ImageError e = fv::compareImages(images[0], images[1]);
    std::printf("tolerance %.0f px: %zu specks unfilled, %zu filled; PSNR between them %.2f dB\n", tolerance, count[0],
                count[1], e.psnr);
    EXPECT_GT(count[0], 20u) << "the view must have specks to fill";
    EXPECT_LE(count[1] * 10, count[0]);
  }
}

// Asking whether an occlusion query has its answer makes the driver flush what was
// drawn when it has not been given the query yet (llvmpipe ends its scene: binning
// and rasterizing stop overlapping). Asked only after a batch of primitives (here:
// never before the frame runs out of nodes), the queries come back later in the
// frame, so the traversal's order changes, but not what is hidden: the same picture,
// nodes still culled. (How many asks flush depends on how far the rasterizer lags
// behind, so the counts are printed, not compared: 162 against 3 on an idle
// machine, 7 against 4 with two builds beside it.)
TEST(Render, BatchedOcclusionQueriesKeepThePictureAndTheCulling) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "150000"}, 512);
  fv::RenderTarget target(512, 384);
  const std::uint32_t batch[2] = {0, 1u << 30};
  const auto f = settledVariants<2>(
      forest, target, [&](std::size_t k, fv::DriverOptions& o) { o.renderer.queryBatch = batch[k]; }, 1.5, 3);
  const fv::FrameStats& every = f[0].stats;
  const fv::FrameStats& batched = f[1].stats;
  const fv::ImageError e = fv::compareImages(f[0].image, f[1].image);
  std::printf("query flushes: %llu asking after every node, %llu batched; %llu / %llu box and %llu / %llu draw "
              "queries, %llu / %llu nodes culled; PSNR %.2f dB, coverage error %.5f\n",
              (unsigned long long)every.render.queryFlushes, (unsigned long long)batched.render.queryFlushes,
              (unsigned long long)every.refine.boxQueries, (unsigned long long)batched.refine.boxQueries,
              (unsigned long long)every.refine.drawQueries, (unsigned long long)batched.refine.drawQueries,
              (unsigned long long)every.refine.culledOcclusion, (unsigned long long)batched.refine.culledOcclusion,
              e.psnr, e.coverageError);
  EXPECT_GT(every.refine.drawQueries, 50u) << "the cut's nodes are queried as they are drawn";
  EXPECT_GT(batched.refine.drawQueries, 50u);
  EXPECT_GT(every.render.queryFlushes, 0u) << "the first ask of a frame always finds its query unflushed";
  EXPECT_GT(every.refine.culledOcclusion, 0u);
  EXPECT_GT(batched.refine.culledOcclusion, 0u);
  // Splats and triangles reach the frame in another order, which may move averaged
  // edge pixels by a level or two (as with and without culling above).
  EXPECT_GT(e.psnr, 40.0);
  EXPECT_LT(e.coverageError, 0.002);
}

TEST(Render, SplattingSeveralVoxelsPerInvocationKeepsThePicture) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "scan", {"scan", "--triangles", "150000"}, 512);
  fv::RenderTarget target(512, 384);
  // 1: one voxel per invocation (GPUs); 8: llvmpipe's default; 3: runs that end
  // mid-invocation (node runs are not multiples of 3 * 64).
  const std::uint32_t per[3] = {1, 8, 3};
  const auto f = settledVariants<3>(
      forest, target, [&](std::size_t k, fv::DriverOptions& o) { o.renderer.splatVoxelsPerInvocation = per[k]; }, 3.0, 2);
  ASSERT_GT(f[0].stats.voxelsDrawn(), 1000u) << "the cut is voxels at this distance";
  for (int k = 1; k < 3; ++k) {
    const fv::ImageError e = fv::compareImages(f[0].image, f[k].image);
    std::printf("%u voxels per invocation against 1: PSNR %.2f dB, coverage error %.5f, %llu / %llu voxels drawn\n", per[k],
                e.psnr, e.coverageError, (unsigned long long)f[0].stats.voxelsDrawn(),
                (unsigned long long)f[k].stats.voxelsDrawn());
    // Every voxel is splatted once either way and the sums are integers: the same
    // picture, up to what a cut reached by another arrival order may differ in.
    EXPECT_GT(e.psnr, 50.0);
    EXPECT_LT(e.coverageError, 1e-3);
  }
}

// splat.comp is four programs, depth and colour for K1 and for K2, the K2 voxels in
// dispatches of their own: in class colours (red K2, yellow K1), the compute path
// must draw each class where the GL_POINTS reference path draws it.
TEST(Render, ComputeSplatsDrawEveryVoxelClassWherePointsDo) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  // Coarse voxels (256 a node) for K2's share: 3.5% of the voxels, 0.04% at 2048.
  const fs::path forest = buildForest(d, "assembly", {"assembly", "--triangles", "150000"}, 512, 256);
  fv::RenderTarget target(512, 384);
  const auto f = settledVariants<2>(
      forest, target,
      [](std::size_t k, fv::DriverOptions& o) {
        o.tolerancePx = 3.0;  // a cut of voxels, large on screen
        o.renderer.classColors = true;
        o.renderer.splats = k == 0 ? fv::SplatPath::Compute : fv::SplatPath::Points;
      },
      1.0, 2);
  ASSERT_GT(f[0].stats.refine.prims[2], 100u) << "the cut has K2 voxels at this distance";
  ASSERT_GT(f[0].stats.refine.prims[0] + f[0].stats.refine.prims[1], 1000u) << "and K1 voxels";
  // Pixels of one tint: red for K2, yellow for K1 (lit, so by hue, not value).
  const auto count = [](const fv::Image& img, bool k2) {
    std::size_t n = 0;
    for (const glm::vec4& p : img.pixels) {
      if (p.r < 0.2f) continue;
      const bool red = p.g < 0.35f * p.r && p.b < 0.35f * p.r, yellow = p.g > 0.7f * p.r && p.b < 0.35f * p.r;
      n += k2 ? red : yellow;
    }
    return n;
  };
  for (bool k2 : {false, true}) {
    const std::size_t compute = count(f[0].image, k2), points = count(f[1].image, k2);
    std::printf("%s pixels: compute %zu, points %zu\n", k2 ? "K2 (red)" : "K1 (yellow)", compute, points);
    EXPECT_GT(points, k2 ? 20u : 1000u);
    // Compute splats are elliptical and blended, points square and not: the counts
    // differ, but a class missing from a dispatch would leave next to none.
    EXPECT_GT(compute, points / 3);
    EXPECT_LT(compute, points * 3);
  }
}

namespace {

// The same forest in two drivers without node-level occlusion culling (so that both
// refine the same cut), cluster culling on in the first and off in the second.
struct ClusterCullingPair {
  std::unique_ptr<fv::FrameDriver> drivers[2];
  glm::dvec3 lo, hi;
  ClusterCullingPair(const fs::path& forest, double tolerance) {
    for (int k = 0; k < 2; ++k) {
      fv::DriverOptions o = options(tolerance);
      o.occlusionCulling = false;
      o.renderer.clusterCulling = k == 0;
      drivers[k] = std::make_unique<fv::FrameDriver>(o);
      openForest(*drivers[k], forest, &lo, &hi);
    }
  }
  // Frame i in both, from the framing view at `distance` turned 30 + 6 i degrees
  // (frame 0 settled; with `freeze`, later frames keep its cut): their figures, and
  // how far apart their pictures are.
  fv::ImageError frame(int i, double distance, fv::RenderTarget& target, fv::FrameStats st[2], bool freeze) {
    const fv::View v = fv::framingView(lo, hi, 30 + 6 * i, 20, target.width(), target.height(), 50, distance);
    fv::Image img[2];
    for (int k = 0; k < 2; ++k) {
      st[k] = i == 0 ? settle(*drivers[k], v, target) : drivers[k]->frame(v, target);
      img[k] = target.readColor();
      drivers[k]->options().frozen = freeze;
    }
    return fv::compareImages(img[0], img[1]);
  }
};

}  // namespace

// Leaf clusters the last frame's depth hid are left out, and the ones that show
// after all are drawn at the end of the frame, so every frame is the picture it was
// without cluster culling, also while the view moves. At full resolution and without
// node-level occlusion culling the cut is every leaf whatever came before, so the
// two runs draw the same cut frame by frame.
TEST(Render, ClusterCullingLeavesEveryFrameAsItWasAlsoWhileTheViewMoves) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "150000"}, 2048);
  fv::RenderTarget target(384, 288);
  ClusterCullingPair pair(forest, 0.0);
  std::uint64_t culled = 0, late = 0, tested = 0, triangles = 0;
  for (int i = 0; i < 12; ++i) {
    // Settled, then turning 6 degrees a frame: what the last frame hid shows now.
    fv::FrameStats st[2];
    const fv::ImageError e = pair.frame(i, 1.0, target, st, false);
    ASSERT_EQ(st[0].refine.prims[3], st[1].refine.prims[3]) << "frame " << i << ": the same cut";
    EXPECT_EQ(st[1].render.culledTriangles, 0u);
    EXPECT_EQ(st[1].trianglesDrawn(), st[1].refine.prims[3]);
    EXPECT_LE(st[0].render.culledTriangles, st[0].refine.prims[3]);
    culled += st[0].render.culledTriangles;
    late += st[0].render.lateClusters;
    tested += st[0].render.testedClusters;
    triangles += st[0].refine.prims[3];
    // Equal depths may resolve the other way where the late clusters are drawn.
    EXPECT_GT(e.psnr, 50.0) << "frame " << i;
    EXPECT_LT(e.coverageError, 1e-4) << "frame " << i;
  }
  std::printf("cluster culling: %llu of %llu triangles culled, %llu of %llu clusters drawn late\n",
              (unsigned long long)culled, (unsigned long long)triangles, (unsigned long long)late, (unsigned long long)tested);
  EXPECT_GT(culled, triangles / 10) << "a model with hidden layers: clusters must be culled";
  EXPECT_GT(late, 0u) << "turning, some clusters hidden the frame before must show";
}

// Voxel clusters too: a cut of splats only (leaves of 128 triangles, seen from 2.5
// framing distances) drawn by the compute pass, settled, then frozen (the
// same cut in both runs) while the view turns 6 degrees a frame.
TEST(Render, ClusterCullingVoxelsKeepsThePictureAlsoWhileTheViewMoves) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "150000"}, 128);
  fv::RenderTarget target(384, 288);
  ClusterCullingPair pair(forest, 1.0);
  std::uint64_t culled = 0, late = 0, voxels = 0;
  double worst = INFINITY;
  for (int i = 0; i < 10; ++i) {
    fv::FrameStats st[2];
    const fv::ImageError e = pair.frame(i, 2.5, target, st, true);
    for (int c = 0; c < 3; ++c) {
      ASSERT_EQ(st[0].refine.prims[c], st[1].refine.prims[c]) << "frame " << i << ": the same cut";
      EXPECT_EQ(st[1].voxelsDrawn(c), st[1].refine.prims[c]);
      EXPECT_LE(st[0].render.culledVoxels[c], st[0].refine.prims[c]);
      culled += st[0].render.culledVoxels[c];
      voxels += st[0].refine.prims[c];
    }
    ASSERT_EQ(st[0].refine.prims[3], 0u) << "voxels only: the late clusters are voxels";
    late += st[0].render.lateClusters;
    // Splats left out change which ones a pixel averages only where they were
    // within the depth epsilon of the front, and then by a level or two.
    EXPECT_GT(e.psnr, 45.0) << "frame " << i;
    EXPECT_LT(e.coverageError, 1e-3) << "frame " << i;
    worst = std::min(worst, e.psnr);
  }
  std::printf("voxel cluster culling: %llu of %llu voxels culled, %llu clusters drawn late, PSNR >= %.1f dB\n",
              (unsigned long long)culled, (unsigned long long)voxels, (unsigned long long)late, worst);
  EXPECT_GT(voxels, 10000u) << "the cut must use voxels";
  EXPECT_GT(culled, voxels / 30) << "a model with hidden layers: clusters must be culled";
  EXPECT_GT(late, 0u) << "turning, some clusters hidden the frame before must show";
}

// A node that was not drawn last frame (new to the cut as the view turns and the
// refinement moves) has no test of its own from last frame: its clusters are tested
// against last frame's depth when it is drawn, and what shows after all is drawn at
// the frame's end. Every view is settled in both runs first, so that each view's
// cut is resident and both runs refine the same cut frame by frame.
TEST(Render, ClusterCullingPredictsNodesNewToTheCutFromTheLastFrame) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "150000"}, 512);
  fv::RenderTarget target(384, 288);
  ClusterCullingPair pair(forest, 1.0);
  const auto view = [&](int i) {
    return fv::framingView(pair.lo, pair.hi, 30 + 9 * i, 20 + 2 * i, target.width(), target.height(), 50, 1.6 - 0.06 * i);
  };
  const int frames = 10;
  for (int i = 0; i < frames; ++i)
    for (auto& driver : pair.drivers) settle(*driver, view(i), target);
  std::uint64_t predicted = 0, late = 0, culled = 0, triangles = 0;
  for (int i = 0; i < frames; ++i) {
    fv::FrameStats st[2];
    fv::Image img[2];
    for (int k = 0; k < 2; ++k) {
      st[k] = pair.drivers[k]->frame(view(i), target);
      img[k] = target.readColor();
    }
    for (int c = 0; c < 4; ++c) ASSERT_EQ(st[0].refine.prims[c], st[1].refine.prims[c]) << "frame " << i << ": the same cut";
    EXPECT_EQ(st[1].render.predictedNodes, 0u);
    predicted += st[0].render.predictedNodes;
    late += st[0].render.lateClusters;
    culled += st[0].render.culledTriangles;
    triangles += st[0].refine.prims[3];
    const fv::ImageError e = fv::compareImages(img[0], img[1]);
    EXPECT_GT(e.psnr, 45.0) << "frame " << i;
    EXPECT_LT(e.coverageError, 1e-3) << "frame " << i;
  }
  std::printf("predicted: %llu nodes tested against last frame's depth, %llu clusters drawn late, %llu of %llu "
              "triangles culled\n",
              (unsigned long long)predicted, (unsigned long long)late, (unsigned long long)culled,
              (unsigned long long)triangles);
  EXPECT_GT(predicted, 0u) << "the cut must change as the view moves";
  EXPECT_GT(culled, 0u);
}

// Where the finest voxels still project over the tolerance the cut is leaves (here at
// 3 framing distances, with the test forests' coarse voxels), and a
// leaf's coarser levels stand in for it where their error projects to under half
// the tolerance: far fewer triangles for nearly the picture. (That leaves at
// different levels meet without cracks is LeafSimplifier's test: borders kept edge
// for edge. Here a crack at a silhouette would show the background, coverage.)
TEST(Render, LeafLevelsDrawFewerTrianglesForNearlyThePicture) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "150000"}, 2048);
  fv::RenderTarget target(384, 288);
  // Levels within half the tolerance; leaves whole; full resolution; and levels
  // whose triangles must be smaller on screen (leafLodEdge 1, not 1.5).
  Frame f[4];
  const float lodError[4] = {0.5f, 0.0f, 0.5f, 0.5f};
  for (int k = 0; k < 4; ++k) {
    fv::DriverOptions o = options(k == 2 ? 0.0 : 1.0);
    o.renderer.leafLodError = lodError[k];
    if (k == 3) o.renderer.leafLodEdge = 1.0f;
    f[k] = settledFrame(forest, o, target, 30, 20, 3.0);
  }
  const fv::FrameStats& lod = f[0].stats;
  const fv::FrameStats& leaves = f[1].stats;
  EXPECT_GT(lod.render.lodLeaves, 0u);
  EXPECT_EQ(leaves.render.lodLeaves, 0u);
  EXPECT_EQ(f[2].stats.render.lodLeaves, 0u) << "full resolution is every leaf as it is";
  EXPECT_EQ(leaves.render.lodSkippedTriangles, 0u);
  EXPECT_LE(lod.render.lodSkippedTriangles + lod.render.culledTriangles, lod.refine.prims[3]);
  const fv::ImageError e = fv::compareImages(f[0].image, f[1].image);
  const fv::ImageError full[2] = {fv::compareImages(f[0].image, f[2].image), fv::compareImages(f[1].image, f[2].image)};
  std::printf("leaf levels: %llu leaves coarser, %llu of %llu triangles drawn (%llu without); PSNR %.2f dB against "
              "the leaves, %.2f / %.2f dB with / without against full resolution, coverage error %.5f\n",
              (unsigned long long)lod.render.lodLeaves, (unsigned long long)lod.trianglesDrawn(),
              (unsigned long long)lod.refine.prims[3], (unsigned long long)leaves.trianglesDrawn(), e.psnr, full[0].psnr,
              full[1].psnr, e.coverageError);
  // Measured 22.4K against 52.6K (the cut's 102K less its hidden clusters).
  EXPECT_LT(lod.trianglesDrawn() * 10, leaves.trianglesDrawn() * 6) << "at least 40% fewer triangles";
  // Sub-pixel detail smooths out (shading, mostly; measured 39.1 dB at half the
  // tolerance, which uses more of the levels than the default); a crack or a
  // misplaced level would show as a block of error or as background.
  EXPECT_GT(e.psnr, 30.0);
  EXPECT_LT(e.coverageError, 0.003);
  // Smaller triangles only: the edge bound holds back levels the error allowed.
  // Measured 34.3K triangles, 44.3 dB against the leaves.
  const fv::FrameStats& small = f[3].stats;
  const fv::ImageError se = fv::compareImages(f[3].image, f[1].image);
  std::printf("leaf levels with edges up to 1 tolerance: %llu leaves coarser, %llu triangles drawn; PSNR %.2f dB "
              "against the leaves\n",
              (unsigned long long)small.render.lodLeaves, (unsigned long long)small.trianglesDrawn(), se.psnr);
  EXPECT_GT(small.trianglesDrawn(), lod.trianglesDrawn());
  EXPECT_LT(small.trianglesDrawn(), leaves.trianglesDrawn());
  EXPECT_GT(se.psnr, e.psnr);
}

TEST(Render, FrameBudgetCoarsensTheToleranceWithinItsBoundsAndGivesItBack) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "150000"}, 128);
  fv::RenderTarget target(512, 384);
  fv::FrameDriver driver(options(1.0));
  glm::dvec3 lo, hi;
  openForest(driver, forest, &lo, &hi);
  const fv::View v = fv::framingView(lo, hi, 30, 20, 512, 384);
  const fv::FrameStats fixed = settle(driver, v, target);
  EXPECT_EQ(fixed.tolerancePx, 1.0);
  // A budget no frame can meet: the first step goes as far as the refiner's
  // look-ahead reaches (4x, the ceiling here) where a parent would stand in, always
  // within the floor and the ceiling.
  driver.options().frameBudgetMs = 1e-3;
  driver.options().maxTolerancePx = 4.0;
  EXPECT_EQ(driver.frame(v, target).tolerancePx, 1.0);
  const fv::FrameStats coarse = driver.frame(v, target);
  EXPECT_GT(coarse.tolerancePx, 1.0);
  EXPECT_LE(coarse.tolerancePx, 4.0);
  EXPECT_LT(coarse.primitives(), fixed.primitives());
  EXPECT_GT(coarse.refine.drawn, 0u);
  fv::FrameStats s;
  for (int f = 0; f < 8; ++f) {
    s = driver.frame(v, target);
    EXPECT_GE(s.tolerancePx, 1.0);
    EXPECT_LE(s.tolerancePx, 4.0);
  }
  // A budget every frame meets: back to the user's tolerance, a step at a time.
  driver.options().frameBudgetMs = 1e6;
  for (int f = 0; f < 12; ++f) s = driver.frame(v, target);
  EXPECT_EQ(s.tolerancePx, 1.0);
  // The +/- keys move the floor; the governor never goes under it.
  driver.options().tolerancePx = 1.5;
  EXPECT_EQ(driver.frame(v, target).tolerancePx, 1.5);
  // A frozen cut reports the tolerance it was refined at, whatever the budget does.
  driver.options().frameBudgetMs = 1e-3;
  driver.options().frozen = true;
  for (int f = 0; f < 3; ++f) EXPECT_EQ(driver.frame(v, target).tolerancePx, 1.5);
}

TEST(Render, VoxelsOverTheComputeLimitAreDrawnAsPoints) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "150000"}, 128);
  fv::RenderTarget target(512, 384);
  fv::Image img[2];
  fv::FrameStats st[2];
  for (int k = 0; k < 2; ++k) {
    fv::DriverOptions o = options(6.0);
    if (k == 1) o.renderer.computeSplatMaxPx = 3.0f;  // all compute (the default), then over 3 px as points
    Frame f = settledFrame(forest, o, target, 30, 20);
    st[k] = f.stats;
    img[k] = std::move(f.image);
  }
  EXPECT_EQ(st[0].render.pointNodes, 0u);
  EXPECT_GT(st[1].render.pointNodes, 0u);
  EXPECT_GT(st[1].refine.averageVoxelPx(), 3.0);
  const fv::ImageError e = fv::compareImages(img[0], img[1]);
  std::printf("coarse voxels, compute vs points: PSNR %.2f dB, coverage error %.4f\n", e.psnr, e.coverageError);
  // The same surfaces, less well drawn: points are not blended (2.6-3.2 dB less than
  // compute splats at 4 px in fv-bench); measured 24.1 dB here.
  EXPECT_GT(e.psnr, 21.0);
  EXPECT_LT(e.coverageError, 0.03);
}

// Culling back faces is only for models seen from outside their surface. The scan
// is closed but for its foot: seen from above, culling must change nothing; seen
// from below, into the open foot, whose inside is all back faces, it must leave
// those undrawn (at full resolution, where every primitive is a leaf triangle), and
// so must a scene's per-instance switch.
TEST(Render, CullingBackFacesDropsOnlyTheBacks) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "scan", {"scan", "--triangles", "60000"});
  fv::RenderTarget target(256, 192);
  const auto covered = [](const fv::Image& img) {
    std::size_t n = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) n += img.at(x, y).a > 0.0f;
    return n;
  };
  for (double tolerance : {1.0, 0.0}) {
    fv::Image images[2][2];  // [culled][closed side, open foot]
    for (int cull = 0; cull < 2; ++cull) {
      fv::DriverOptions o = options(tolerance);
      o.renderer.cullBackFaces = cull == 1;
      for (int side = 0; side < 2; ++side)
        images[cull][side] = settledFrame(forest, o, target, 30, side == 0 ? 40 : -40, 1.5).image;
    }
    const fv::ImageError closed = fv::compareImages(images[0][0], images[1][0]);
    const fv::ImageError open = fv::compareImages(images[0][1], images[1][1]);
    std::printf("tolerance %.0f: culled vs two-sided, closed side %.2f dB, coverage error %.4f; open foot %.2f dB, %.4f\n",
                tolerance, closed.psnr, closed.coverageError, open.psnr, open.coverageError);
    // From the closed side every back face is hidden behind a front one: measured
    // 53 / 60 dB (what differs is the order of equal-depth fragments at silhouettes).
    EXPECT_GT(closed.psnr, 45.0);
    EXPECT_LT(closed.coverageError, 0.001);
    if (tolerance == 0.0) {
      EXPECT_LT(covered(images[1][1]) + 200, covered(images[0][1]));  // measured 690 pixels fewer
      EXPECT_GT(open.coverageError, 0.004);
      // The scene's per-instance switch does the same for its instance alone.
      fv::test::writeFile(d / "culled.json", R"({"instances": [{"forest": "scan.fvf", "cull_backfaces": true}]})");
      fv::FrameDriver driver(options(0.0));
      fv::loadScene(d / "culled.json", driver.scene(), driver.library());
      glm::dvec3 lo, hi;
      fv::sceneBounds(driver.scene(), &lo, &hi);
      settle(driver, fv::framingView(lo, hi, 30, -40, 256, 192, 50, 1.5), target);
      const fv::Image perInstance = target.readColor();
      EXPECT_GT(fv::compareImages(perInstance, images[1][1]).psnr, 45.0);
      EXPECT_EQ(covered(perInstance), covered(images[1][1]));
    }
  }
}

// Budgets that do not come out even. A GPU budget that is no whole number of
// 256-byte pages gave an arena a few hundred bytes short of it, which beginFrame took
// for a larger budget: a new arena, and an empty GPU cache, every frame. An upload
// budget smaller than a node refused that node on every frame (and a root so, its
// whole tree). (The RAM side: NodeStore.ANodeLargerThanTheRamBudget...)
TEST(Render, UnevenAndTinyBudgetsStillDrawAndKeepTheCache) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "scan", {"scan", "--triangles", "60000"});
  fv::RenderTarget target(256, 192);
  fv::DriverOptions o = options(1.0);
  o.renderer.gpuBudgetBytes = (300ull << 20) + 1000;
  const Frame uneven = settledFrame(forest, o, target, 30, 20, 1.0, 3);
  EXPECT_EQ(uneven.stats.render.uploads, 0u) << "the GPU cache was emptied between frames";
  EXPECT_GT(uneven.stats.gpuBytes, 0u);
  const Frame reference = settledFrame(forest, options(1.0), target, 30, 20, 1.0, 0);
  const fv::ImageError same = fv::compareImages(uneven.image, reference.image);
  EXPECT_GT(same.psnr, 60.0);

  // A budget lowered well below what the pages hold gives their memory back.
  {
    fv::FrameDriver driver(options(1.0));
    glm::dvec3 lo, hi;
    openForest(driver, forest, &lo, &hi);
    const fv::View v = fv::framingView(lo, hi, 30, 20, target.width(), target.height());
    const fv::FrameStats before = settle(driver, v, target);
    driver.options().renderer.gpuBudgetBytes = 8ull << 20;
    const fv::FrameStats after = settle(driver, v, target);
    EXPECT_LE(after.gpuAllocatedBytes, 8ull << 20);
    EXPECT_GT(before.gpuAllocatedBytes, after.gpuAllocatedBytes);
    EXPECT_GT(fv::compareImages(target.readColor(), reference.image).psnr, 40.0);
  }

  o = options(1.0);
  o.renderer.uploadBytesPerFrame = 1024;  // smaller than any node
  const Frame tinyUpload = settledFrame(forest, o, target, 30, 20, 1.0, 0);
  EXPECT_GT(tinyUpload.stats.render.uploads + tinyUpload.stats.gpuBytes, 0u);
  EXPECT_GT(fv::compareImages(tinyUpload.image, reference.image).psnr, 40.0) << "the tree was never drawn";
}

// Caches far smaller than the view wants: the cut settles coarser where it must and
// stays. Before the last two frames' nodes were protected from eviction (LruCache.h),
// bursts of arrivals pushed out the roots the refinement starts from, and 6-18 of
// these 31 frames came out empty.
TEST(Render, CachesSmallerThanTheViewKeepACutAndNeverDrawNothing) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "100000"});  // 3.4 MB of nodes
  const auto r = runTool("farvoxels", {"--headless", forest.string(), "--camera-path", "orbit", "--fps", "3", "--ram-cache", "1",
                                       "--gpu-cache", "2", "--width", "256", "--height", "192", "--out", (d / "run").string(), "-q"});
  ASSERT_EQ(r.status, 0) << r.err;
  const StatsTable stats = parseStats(fv::test::readFile(d / "run" / "stats.csv"));
  const std::size_t drawn = stats.column("nodes_drawn"), ram = stats.column("ram_bytes"), gpu = stats.column("gpu_bytes"),
                    noRoom = stats.column("ram_no_room"), refused = stats.column("uploads_refused");
  ASSERT_LT(refused, stats.names.size());
  bool drew = false;
  int frames = 0, empty = 0;
  std::uint64_t turnedAway = 0;
  for (const std::vector<std::string>& v : stats.rows) {
    ++frames;
    if (std::stoull(v[drawn]) > 0) drew = true;
    else if (drew) ++empty;  // before the root first arrives a frame has nothing to draw
    EXPECT_LE(std::stoull(v[ram]), 1ull << 20) << "frame " << frames;
    EXPECT_LE(std::stoull(v[gpu]), 2ull << 20) << "frame " << frames;
    turnedAway += std::stoull(v[noRoom]) + std::stoull(v[refused]);
  }
  EXPECT_EQ(frames, 31);
  EXPECT_TRUE(drew);
  EXPECT_EQ(empty, 0) << "frames that drew nothing once the root had arrived";
  EXPECT_GT(turnedAway, 0u) << "the caches were not too small: the test tests nothing";

  // The same budgets set while running, on a settled view (the window's [ and ]):
  // the GPU cache starts afresh in a smaller arena, the RAM cache keeps what it can,
  // and every frame still draws; raised again, the picture comes back.
  fv::RenderTarget target(256, 192);
  fv::FrameDriver driver(options(1.0));
  glm::dvec3 lo, hi;
  openForest(driver, forest, &lo, &hi);
  const fv::View v = fv::framingView(lo, hi, 30, 20, target.width(), target.height());
  settle(driver, v, target);
  const fv::Image settled = target.readColor();
  driver.options().ramBudgetBytes = 1ull << 20;
  driver.options().renderer.gpuBudgetBytes = 2ull << 20;
  for (int i = 0; i < 20; ++i) {
    const fv::FrameStats s = driver.frame(v, target);
    EXPECT_GT(s.refine.drawn, 0u) << "frame " << i << " after the budgets were lowered";
    EXPECT_LE(s.ramBytes, 1ull << 20);
    EXPECT_LE(s.gpuBytes, 2ull << 20);
  }
  driver.options().ramBudgetBytes = 256ull << 20;
  driver.options().renderer.gpuBudgetBytes = 256ull << 20;
  settle(driver, v, target);
  EXPECT_GT(fv::compareImages(target.readColor(), settled).psnr, 50.0);

  // The same under a frozen cut: once the caches no longer hold it, it is made again
  // from the camera (one frame may miss it), never left undrawn.
  driver.options().frozen = true;
  driver.frame(v, target);
  driver.options().ramBudgetBytes = 1ull << 20;
  driver.options().renderer.gpuBudgetBytes = 2ull << 20;
  // The share of the picture that is not the background (its corner's colour).
  const auto covered = [](const fv::Image& im) {
    std::size_t n = 0;
    for (const glm::vec4& p : im.pixels) n += p != im.pixels.front();
    return double(n) / double(im.pixels.size());
  };
  const double full = covered(settled);
  ASSERT_GT(full, 0.1);
  std::string coverage;
  int emptyFrozen = 0;
  for (int i = 0; i < 10; ++i) {
    driver.frame(v, target);
    const double c = covered(target.readColor());
    coverage += ' ';
    coverage += std::to_string(c / full);
    // The frame the budgets drop in, and the one that makes the cut again while
    // the new GPU arena fills, may miss much of it; after that it is whole.
    if (i >= 3) {
      EXPECT_GT(c, 0.5 * full) << "frozen frame " << i << ", coverage against the settled frame:" << coverage;
    }
    emptyFrozen += c < 0.5 * full;
  }
  EXPECT_LE(emptyFrozen, 2) << coverage;
}

// A still view whose cut the GPU cache cannot hold settles and then reads nothing:
// a node read while the cache refuses the cut's uploads for lack of room could not
// be drawn, only push an earlier read out of RAM, to be read again a few frames
// later (a window that never went still, reading a node every frame).
TEST(Render, AGpuCacheTooSmallForTheViewSettlesAndReadsNothingMore) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "100000"});  // 3.4 MB of nodes
  fv::RenderTarget target(256, 192);
  std::uint64_t refusedForRoom = 0;
  for (const std::uint64_t gpuKiB : {1024, 1536, 2048}) {
    fv::DriverOptions o = options(1.0);
    o.ramBudgetBytes = 1ull << 20;
    o.renderer.gpuBudgetBytes = gpuKiB << 10;
    fv::FrameDriver driver(o);
    glm::dvec3 lo, hi;
    openForest(driver, forest, &lo, &hi);
    const fv::View v = fv::framingView(lo, hi, 30, 20, target.width(), target.height());
    EXPECT_TRUE(driver.settle(v, target, 200).settled()) << gpuKiB << " KiB";
    std::uint64_t issued = 0, arrived = 0;
    for (int i = 0; i < 20; ++i) {
      const fv::FrameStats s = driver.frame(v, target);
      EXPECT_GT(s.refine.drawn, 0u);
      issued += s.store.issued.issued;
      arrived += s.store.arrived;
      refusedForRoom += s.render.noRoomUploads;
    }
    EXPECT_EQ(issued, 0u) << gpuKiB << " KiB: reads asked for after the cut settled";
    EXPECT_EQ(arrived, 0u) << gpuKiB << " KiB";
  }
  EXPECT_GT(refusedForRoom, 0u) << "the GPU cache was not too small: the test tests nothing";
}

TEST(Render, CorruptPayloadIsSkippedLoggedAndTheFrameStillDrawn) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "scan", {"scan", "--triangles", "60000"});
  const auto idx = fv::openLocalForest(forest).trees[0];
  std::uint32_t leaf = 0;
  for (std::uint32_t i = 0; i < idx.nodes.size(); ++i)
    if (idx.nodes[i].flags & fv::kNodeLeaf) leaf = i;
  std::string dat = fv::test::readFile(forest / "tree-0.dat");
  dat[idx.nodes[leaf].payloadOffset + 20] ^= 0x7F;
  fv::test::writeFile(forest / "tree-0.dat", dat);
  std::vector<std::string> log;
  fv::FrameDriver driver(options(1e-9), [&](const std::string& m) { log.push_back(m); });
  glm::dvec3 lo, hi;
  openForest(driver, forest, &lo, &hi);
  fv::RenderTarget target(320, 240);
  const fv::FrameStats s = settle(driver, fv::framingView(lo, hi, 0, 10, 320, 240), target);
  EXPECT_EQ(s.badNodes, 1u);
  ASSERT_EQ(log.size(), 1u);
  EXPECT_NE(log[0].find("node " + std::to_string(leaf)), std::string::npos) << log[0];
  EXPECT_GT(s.refine.drawn, 1u);
  const fv::Image img = target.readColor();
  double covered = 0;
  for (const auto& p : img.pixels) covered += p.a;
  EXPECT_GT(covered / double(img.pixels.size()), 0.05);  // the statue is there, its parent fills the hole

  // A damaged root has no parent to stand in: the forest is refused when opened,
  // in one line naming it, rather than its tree never drawn.
  dat = fv::test::readFile(forest / "tree-0.dat");
  dat[idx.nodes[0].payloadOffset + 20] ^= 0x7F;
  fv::test::writeFile(forest / "tree-0.dat", dat);
  const auto r = runTool("farvoxels", {"--headless", forest.string(), "--camera-path", "orbit", "--width", "64", "--height",
                                       "48", "--out", (d / "run").string(), "-q"});
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("the root of tree 0 cannot be read or is damaged"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(forest.filename().string()), std::string::npos) << r.err;
}

TEST(Render, ModelAt1e7LooksTheSameAsAtTheOrigin) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path nearF = buildForest(d, "near", {"scan", "--triangles", "60000"});
  const fs::path farF = buildForest(d, "far", {"scan", "--triangles", "60000", "--offset", "1e7", "-3e6", "0"});
  fv::Image img[2];
  for (int k = 0; k < 2; ++k) {
    fv::FrameDriver driver(options(1.0));
    glm::dvec3 lo, hi;
    openForest(driver, (k ? farF : nearF), &lo, &hi);
    fv::RenderTarget target(400, 300);
    settle(driver, fv::framingView(lo, hi, 20, 15, 400, 300, 50, 0.7), target);
    img[k] = target.readColor();
  }
  const fv::ImageError e = fv::compareImages(img[1], img[0]);
  EXPECT_GT(e.psnr, 45.0);  // float rounding of the offset only
  EXPECT_LT(e.coverageError, 0.002);
}

// A negative scale mirrors an instance through its origin. Seen from a camera, the
// mirrored model is the plain one seen from the mirrored camera, flipped left to
// right (the eye, target and up all negated keep the camera's right vector). With
// the sun off the shading depends on the view alone, so the two pictures agree in
// colour too: a wrong winding would light the back of every face (two-sided), or
// cull the front ones.
TEST(Render, AMirroredInstanceIsTheMirrorImage) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "a", {"assembly", "--triangles", "30000"});
  fv::test::writeFile(d / "mirror.json", R"({"instances": [{"forest": "a.fvf", "scale": -1}]})");
  fv::RenderTarget target(160, 120);
  for (bool cull : {false, true}) {
    fv::DriverOptions o = options(1.0);
    o.renderer.cullBackFaces = cull;
    o.renderer.lighting.sun = 0.0f;
    fv::FrameDriver mirrored(o), plain(o);
    fv::loadScene(d / "mirror.json", mirrored.scene(), mirrored.library());
    glm::dvec3 lo, hi;
    openForest(plain, forest, &lo, &hi);
    fv::View v = fv::framingView(-hi, -lo, 30, 20, target.width(), target.height());  // the mirrored model's box
    settle(mirrored, v, target);
    const fv::Image a = target.readColor();
    v.eye = -v.eye;
    v.target = -v.target;
    v.up = -v.up;
    settle(plain, v, target);
    const fv::Image b = target.readColor();
    fv::Image flipped(b.width, b.height);
    std::size_t covered = 0;
    for (int y = 0; y < b.height; ++y)
      for (int x = 0; x < b.width; ++x) {
        flipped.at(b.width - 1 - x, y) = b.at(x, y);
        covered += a.at(x, y) != a.pixels.front();
      }
    EXPECT_GT(covered, a.pixels.size() / 20) << cull;
    EXPECT_GT(fv::compareImages(a, flipped).psnr, 35.0) << "back faces culled: " << cull;
  }
}

// Doubles hold a model's detail to about 1e15 times its size from the origin, and
// squared distances overflow past ~1e154: a transform beyond either is refused, with
// the instance named, instead of drawing an empty or collapsed picture.
TEST(Scene, InstancesBeyondWhatDoublesHoldAreRefused) {
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "a", {"assembly", "--triangles", "5000"});
  const auto load = [&](const std::string& fields) {
    fv::test::writeFile(d / "s.json", R"({"instances": [{"forest": ")" + forest.string() + "\"" + fields + "}]}");
    fv::Scene scene;
    fv::ForestLibrary lib;
    fv::loadScene(d / "s.json", scene, lib);
    return scene.forests.size();
  };
  EXPECT_EQ(load(R"(, "translate": [1e12, 0, 0])"), 1u);
  for (const char* bad : {R"(, "translate": [1e18, 0, 0])", R"(, "scale": 1e300)", R"(, "scale": 1e-200)", R"(, "translate": [1.7e308, 0, 0], "scale": 10)"}) {
    try {
      load(bad);
      ADD_FAILURE() << bad;
    } catch (const fv::Error& e) {
      EXPECT_NE(std::string(e.what()).find("s.json: instance 0: "), std::string::npos) << e.what();
    }
  }
}

// A tiny model (1e-12 of a unit) is drawn as a unit one is: its orbit, near plane
// and framing scale with it. (A fixed near plane of 1e-9 clipped it all away.)
TEST(Render, ATinyModelIsDrawnLikeAUnitOne) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "a", {"assembly", "--triangles", "5000"});
  for (const char* scale : {"1", "1e-12"}) {
    fv::test::writeFile(d / "s.json", R"({"instances": [{"forest": ")" + forest.string() + R"(", "scale": )" + scale + "}]}");
    const auto r = runTool("farvoxels", {"--headless", "--scene", (d / "s.json").string(), "--camera-path", "orbit", "--width",
                                         "96", "--height", "72", "--fps", "3", "--out", (d / scale).string(), "-q"});
    ASSERT_EQ(r.status, 0) << r.err;
    std::istringstream lines(fv::test::readFile(d / scale / "stats.csv"));
    std::string line;
    std::getline(lines, line);
    int frames = 0;
    while (std::getline(lines, line)) {
      ++frames;
      // nodes_drawn is the fourth column
      std::istringstream cells(line);
      std::string cell;
      for (int c = 0; c < 4; ++c) std::getline(cells, cell, ',');
      EXPECT_GT(std::stoll(cell), 0) << "scale " << scale << ": " << line;
    }
    EXPECT_EQ(frames, 31) << scale;
  }
}

TEST(Render, TwoInstancesShareOneForest) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "30000"});
  fv::test::writeFile(d / "scene.json", R"({"instances": [{"forest": "iso.fvf"},
      {"forest": "iso.fvf", "translate": [150, 0, 0], "rotate_deg": [0, 0, 45], "scale": 0.5}]})");
  fv::FrameDriver driver(options(1.0));
  fv::loadScene(d / "scene.json", driver.scene(), driver.library());
  ASSERT_EQ(driver.scene().forests.size(), 2u);
  EXPECT_EQ(driver.scene().forests.at(0).forest, driver.scene().forests.at(1).forest);
  glm::dvec3 lo, hi;
  fv::sceneBounds(driver.scene(), &lo, &hi);
  EXPECT_GT(hi.x, 150.0);  // the second instance sits beyond x = 150
  fv::RenderTarget target(400, 200);
  const fv::FrameStats s = settle(driver, fv::framingView(lo, hi, -90, 30, 400, 200), target);
  EXPECT_GT(s.refine.drawn, 2u);
  const fv::Image img = target.readColor();
  // Both halves of the picture hold a model.
  double left = 0, right = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) (x < img.width / 2 ? left : right) += img.at(x, y).a;
  EXPECT_GT(left, 100.0);
  EXPECT_GT(right, 100.0);
}

// The same forest read from disk and from a web server (HTTP range requests, as
// any static file server answers them) draws the same picture, to the bit; the
// executable takes a URL where it takes a path, and so does a scene file.
TEST(Render, AForestServedOverHttpDrawsWhatItDrawsFromDisk) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "30000"});
  fv::test::HttpTestServer server(d.path());
  const std::string url = server.url() + "/iso.fvf";
  fv::RenderTarget target(320, 240);
  const Frame local = settledFrame(forest, options(1.0), target, 30, 20);
  const Frame remote = settledFrame(url, options(1.0), target, 30, 20);
  EXPECT_GT(server.requests.load(), remote.stats.refine.drawn);
  EXPECT_EQ(remote.stats.refine.drawn, local.stats.refine.drawn);
  ASSERT_EQ(remote.image.pixels.size(), local.image.pixels.size());
  EXPECT_TRUE(remote.image.pixels == local.image.pixels);

  // A URL on the command line, and in a scene file elsewhere (not resolved against
  // the scene's directory, as a relative path is).
  auto r = runTool("farvoxels", {"--headless", url, "--camera-path", "orbit", "--max-frames", "3", "--width", "64", "--height",
                                 "48", "--out", (d / "run").string(), "-q"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(d / "run" / "stats.csv"));
  fs::create_directories(d / "scenes");
  fv::test::writeFile(d / "scenes" / "s.json", R"({"instances": [{"forest": ")" + url + R"("}]})");
  fv::FrameDriver driver(options(1.0));
  fv::loadScene(d / "scenes" / "s.json", driver.scene(), driver.library());
  ASSERT_EQ(driver.scene().forests.size(), 1u);
  EXPECT_EQ(driver.scene().names.get(driver.scene().forests.entity(0))->value, "iso.fvf");
  // Readers mostly wait on a server: with a forest over HTTP there are more.
  driver.frame(fv::framingView(glm::dvec3(0.0), glm::dvec3(100.0), 0, 10, 320, 240), target);
  EXPECT_GE(driver.store().fetch().workers(), fv::DriverOptions{}.remoteIoWorkers);
  // Gone: the one line says which server and file.
  fv::test::writeFile(d / "scenes" / "gone.json", R"({"instances": [{"forest": ")" + server.url() + R"(/none.fvf"}]})");
  r = runTool("farvoxels", {"--headless", "--scene", (d / "scenes" / "gone.json").string(), "--camera-path", "orbit",
                            "--out", (d / "run2").string(), "-q"});
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(server.url() + "/none.fvf/forest.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("HTTP 404"), std::string::npos) << r.err;
}

TEST(Render, HeadlessBenchModeWritesStatsAndFrames) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "a", {"assembly", "--triangles", "30000"});
  const auto r = runTool("farvoxels", {"--headless", forest.string(), "--camera-path", "orbit", "--width", "160", "--height",
                                       "120", "--out", (d / "run").string(), "--frames", "png", "--max-frames", "6", "-q"});
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string csv = fv::test::readFile(d / "run" / "stats.csv");
  const std::string required =
      "frame,ms,nodes_visited,nodes_drawn,culled_frustum,culled_occlusion,prims_k1a,prims_k1b,prims_k2,prims_tri,"
      "avg_proj_px,max_proj_px,ram_bytes,gpu_bytes,ram_hit_rate,gpu_hit_rate,bytes_fetched,pending_fetches,rss_bytes";
  EXPECT_EQ(csv.rfind(required, 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7);
  {  // every row has a value for every column
    std::istringstream lines(csv);
    std::string line;
    std::getline(lines, line);
    const auto columns = std::count(line.begin(), line.end(), ',');
    while (std::getline(lines, line)) EXPECT_EQ(std::count(line.begin(), line.end(), ','), columns) << line;
  }
  for (int i = 0; i < 6; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "frame-%05d.png", i);
    EXPECT_TRUE(fs::exists(d / "run" / name)) << name;
  }
  const auto summary = nlohmann::json::parse(fv::test::readFile(d / "run" / "summary.json"));
  EXPECT_EQ(summary["frames"].get<int>(), 6);
  {  // a shorter run into the same directory replaces the frames too, not only stats.csv
    fv::test::writeFile(d / "run" / "notes.txt", "mine");
    const auto again = runTool("farvoxels", {"--headless", forest.string(), "--camera-path", "orbit", "--width", "160", "--height",
                                             "120", "--out", (d / "run2frames").string(), "--frames", "png", "--max-frames", "2", "-q"});
    ASSERT_EQ(again.status, 0) << again.err;
    fs::copy(d / "run2frames" / "frame-00000.png", d / "run" / "keep.png");
    const auto shorter = runTool("farvoxels", {"--headless", forest.string(), "--camera-path", "orbit", "--width", "160", "--height",
                                               "120", "--out", (d / "run").string(), "--frames", "exr", "--max-frames", "2", "-q"});
    ASSERT_EQ(shorter.status, 0) << shorter.err;
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(d / "run")) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    EXPECT_EQ(names, (std::vector<std::string>{"frame-00000.exr", "frame-00001.exr", "keep.png", "notes.txt", "stats.csv",
                                               "summary.json"}));
    fs::remove_all(d / "run2frames");
  }
  {  // frames_over_tolerance counts the rows whose avg_proj_px is over tolerance_px
    const StatsTable stats = parseStats(csv);
    const std::size_t avg = stats.column("avg_proj_px"), tol = stats.column("tolerance_px"), ms = stats.column("ms");
    ASSERT_LT(tol, stats.names.size());
    int over = 0;
    std::vector<double> times;
    for (const std::vector<std::string>& v : stats.rows) {
      if (std::stod(v[avg]) > std::stod(v[tol])) ++over;
      times.push_back(std::stod(v[ms]));
    }
    EXPECT_EQ(summary["frames_over_tolerance"].get<int>(), over);
    // Six frames: the median is the mean of the middle two (the CSV rounds to 1 us).
    std::sort(times.begin(), times.end());
    ASSERT_EQ(times.size(), 6u);
    EXPECT_NEAR(summary["median_ms"].get<double>(), 0.5 * (times[2] + times[3]), 2e-3);
    EXPECT_NEAR(summary["max_ms"].get<double>(), times.back(), 2e-3);
    // A cold start draws the root alone for a frame at least (its children are asked
    // for at that frame's end), and the root's voxels are several pixels here.
    EXPECT_GT(over, 0);
  }
  // A scene file and a camera-path file work the same way.
  fv::test::writeFile(d / "s.json", R"({"instances": [{"forest": "a.fvf", "translate": [1e7, 0, 0]}]})");
  fv::test::writeFile(d / "p.json", R"({"keyframes": [{"t": 0, "eye": [10000300, -100, 50], "target": [10000100, 0, 0]},
      {"t": 0.2, "eye": [10000300, 100, 50], "target": [10000100, 0, 0]}]})");
  const auto r2 = runTool("farvoxels", {"--headless", "--scene", (d / "s.json").string(), "--camera-path", (d / "p.json").string(),
                                        "--width", "64", "--height", "48", "--out", (d / "run2").string(), "-q", "--splats", "points",
                                        "--cull-backfaces"});
  ASSERT_EQ(r2.status, 0) << r2.err;
  EXPECT_TRUE(fs::exists(d / "run2" / "stats.csv"));
  EXPECT_TRUE(nlohmann::json::parse(fv::test::readFile(d / "run2" / "summary.json"))["cull_backfaces"].get<bool>());
  // A frame budget no frame meets: coarser, within the ceiling (settled first, so
  // that the cut has nodes with parents to look ahead from). While the cut streams in
  // a frame is all fixed cost, and a coarsening tried then may be judged useless and
  // capped for up to kCapFrames frames; the run outlasts that cap, so a coarser frame
  // is recorded whatever the timing.
  const auto r3 = runTool("farvoxels", {"--headless", forest.string(), "--camera-path", "orbit", "--width", "160", "--height", "120",
                                        "--out", (d / "run3").string(), "--max-frames", "40", "-q", "--frame-budget", "0.001",
                                        "--max-tolerance", "4", "--settle"});
  ASSERT_EQ(r3.status, 0) << r3.err;
  const auto s3 = nlohmann::json::parse(fv::test::readFile(d / "run3" / "summary.json"));
  EXPECT_GT(s3["max_governed_tolerance_px"].get<double>(), 1.0);
  EXPECT_LE(s3["max_governed_tolerance_px"].get<double>(), 4.0);
  EXPECT_EQ(s3["frame_budget_ms"].get<double>(), 0.001);
  EXPECT_NE(fv::test::readFile(d / "run3" / "stats.csv").find(",tolerance_px,"), std::string::npos);
}

// fv-bench end to end on a small model: the CSV, and the report's two instruments
// for where the error comes from (the resolution limit, the error by class).
// A headless run's output directory is one run's alone: never a forest (its rebuild
// would delete the run), never one a run still writes (their frames interleaved),
// and an earlier run's figures go before anything is written (a killed run left the
// old stats.csv beside its own frames). Ctrl-C is honoured while warming up too.
TEST(Render, HeadlessOutputIsOneRunsAlone) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "s", {"scan", "--triangles", "20000"});
  const auto args = [&](const fs::path& out, std::vector<std::string> extra) {
    std::vector<std::string> a = {"--headless", forest.string(), "--camera-path", "orbit", "--width", "64",
                                  "--height", "48", "--out", out.string(), "-q"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  auto r = runTool("farvoxels", args(forest, {"--max-frames", "1"}));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("is a forest"), std::string::npos) << r.err;
  // A scene of hidden instances only would draw nothing: said, not run.
  fv::test::writeFile(d / "hidden.json", R"({"instances": [{"forest": ")" + forest.string() + R"(", "visible": false}]})");
  r = runTool("farvoxels", {"--headless", "--scene", (d / "hidden.json").string(), "--camera-path", "orbit", "--out",
                            (d / "hidden").string(), "-q"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("every instance of the scene is \"visible\": false"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "hidden"));
  EXPECT_EQ(runTool("fv-info", {"--verify", forest.string()}).status, 0);

  const fs::path out = d / "out";
  fs::create_directories(out);
  {
    const int fd = ::open(out.c_str(), O_RDONLY | O_DIRECTORY);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::flock(fd, LOCK_EX), 0);  // as a run writing there holds it
    r = runTool("farvoxels", args(out, {"--max-frames", "1"}));
    ::close(fd);
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("another farvoxels run is writing here"), std::string::npos) << r.err;
  }

  // Started in the background: killed once it wrote a frame, or stopped by Ctrl-C.
  const auto spawn = [&](const std::vector<std::string>& a) {
    const pid_t pid = fv::test::startTool("farvoxels", a);
    EXPECT_NE(pid, 0);
    return pid;
  };
  // The exit status within 60 s; minus the signal for a death by one; or -1000.
  const auto exitStatus = [](pid_t pid) {
    int status = 0;
    for (int i = 0; i < 6000; ++i, std::this_thread::sleep_for(std::chrono::milliseconds(10)))
      if (::waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    return -1000;
  };
  fv::test::writeFile(out / "stats.csv", "old\n");
  fv::test::writeFile(out / "summary.json", "{}\n");
  pid_t pid = spawn(args(out, {"--fps", "100", "--frames", "png"}));
  fv::test::waitUntil([&] { return fs::exists(out / "frame-00002.png"); });
  ::kill(pid, SIGKILL);
  EXPECT_EQ(exitStatus(pid), -SIGKILL);
  EXPECT_TRUE(fs::exists(out / "frame-00002.png"));
  EXPECT_FALSE(fs::exists(out / "stats.csv")) << "the earlier run's figures beside this run's frames";
  EXPECT_FALSE(fs::exists(out / "summary.json"));

  // The run removes this just before it starts catching Ctrl-C (and warms up).
  fv::test::writeFile(out / "summary.json", "{}\n");
  pid = spawn(args(out, {"--warmup", "1000000", "--max-frames", "1"}));
  fv::test::waitUntil([&] { return !fs::exists(out / "summary.json"); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid, SIGINT);
  EXPECT_EQ(exitStatus(pid), 130) << "Ctrl-C during --warmup";
  const auto summary = nlohmann::json::parse(fv::test::readFile(out / "summary.json"));
  EXPECT_EQ(summary["frames"].get<int>(), 0);
  EXPECT_TRUE(summary.value("interrupted", false));
}

TEST(Render, FvBenchReportsTheResolutionLimitAndTheErrorByClass) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "40000"});
  const auto r = runTool("fv-bench", {"--model", (d / "iso.ply").string(), "--forest", forest.string(), "--camera-path", "orbit",
                                      "--tolerances", "1,2,0.125,1", "--samples", "1", "--width", "128", "--height", "96", "--no-meshopt",
                                      "-q", "--out", (d / "bench").string()});
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string csv = fv::test::readFile(d / "bench" / "results.csv");
  EXPECT_EQ(csv.rfind("model,path,tolerance,method,frames,frame_ms,primitives,psnr,ssim,coverage_error\n", 0), 0u);
  // A tolerance given twice is one row; one that two decimals cannot spell keeps its own.
  EXPECT_NE(csv.find(",1.000,farvoxels,"), std::string::npos);
  EXPECT_EQ(csv.find(",1.000,farvoxels,"), csv.rfind(",1.000,farvoxels,"));
  EXPECT_NE(csv.find(",0.125,farvoxels,"), std::string::npos) << csv;
  EXPECT_TRUE(fs::exists(d / "bench" / "images" / "orbit-0-farvoxels-0.125.png"));
  EXPECT_EQ(csv.find("block_average"), std::string::npos);  // the limit is the report's, not a method
  const std::string md = fv::test::readFile(d / "bench" / "report.md");
  EXPECT_NE(md.find("Resolution limit:"), std::string::npos);
  EXPECT_NE(md.find(" 2.00 px "), std::string::npos);  // only tolerances of 2 px and more have one
  EXPECT_EQ(md.find(" 1.00 px "), std::string::npos);
  // Each class row's pixel shares add up to the whole frame.
  for (const std::string tol : {"| 1.00 |", "| 2.00 |"}) {
    const std::size_t at = md.rfind(tol);
    ASSERT_NE(at, std::string::npos) << tol;
    std::istringstream row(md.substr(at + tol.size(), md.find('\n', at) - at - tol.size()));
    double total = 0.0, share = 0.0;
    std::string cell;
    while (std::getline(row, cell, '|'))
      if (std::sscanf(cell.c_str(), " %lf%%", &share) == 1) total += share;
    EXPECT_NEAR(total, 100.0, 0.3) << tol;
  }
}

// A second run into the same directory never mixes with the first or takes the
// user's files: a run refused for a bad camera path removes nothing, only pictures
// by fv-bench's own names go, and two paths whose results would share a name are
// refused. The model's name is a CSV cell however it is spelt.
TEST(Render, FvBenchKeepsWhatIsNotItsOwn) {
  FV_REQUIRE_GL();
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "iso", {"isosurface", "--triangles", "20000"});
  const auto bench = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = {"--model", (d / "iso.ply").string(), "--forest", forest.string(), "--tolerances", "1",
                                     "--samples", "1", "--width", "64", "--height", "48", "--no-meshopt", "-q",
                                     "--out", (d / "bench").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return runTool("fv-bench", args);
  };
  auto r = bench({"--camera-path", "orbit", "--name", "x,\"y"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(fv::test::readFile(d / "bench" / "results.csv").find("\n\"x,\"\"y\",orbit,1.000,farvoxels,"), std::string::npos);
  const fs::path mine = d / "bench" / "images" / "holiday.png", theirs = d / "bench" / "images" / "orbit-0-reference.png";
  fv::test::writeFile(mine, "the user's");
  const fs::path alike = d / "bench" / "images" / "trip-0-holiday-2024.png";  // shaped like fv-bench's names
  fv::test::writeFile(alike, "the user's too");
  ASSERT_TRUE(fs::exists(theirs));
  fv::test::writeFile(d / "back.json", R"({"keyframes": [{"t": 0, "eye": [300, 0, 50], "target": [50, 50, 50], "up": [0, 0, 1]},
      {"t": 2, "eye": [0, 300, 50], "target": [50, 50, 50], "up": [0, 0, 1]}, {"t": 1, "eye": [300, 300, 50], "target": [50, 50, 50], "up": [0, 0, 1]}]})");
  r = bench({"--camera-path", (d / "back.json").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(fs::exists(theirs)) << "a refused run removed the last run's pictures";
  fs::create_directories(d / "a");
  fs::create_directories(d / "b");
  const std::string path = R"({"keyframes": [{"t": 0, "eye": [300, 0, 50], "target": [50, 50, 50], "up": [0, 0, 1]},
      {"t": 1, "eye": [0, 300, 50], "target": [50, 50, 50], "up": [0, 0, 1]}]})";
  fv::test::writeFile(d / "a" / "p.json", path);
  fv::test::writeFile(d / "b" / "p.json", path);
  r = bench({"--camera-path", (d / "a" / "p.json").string(), "--camera-path", (d / "b" / "p.json").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("rename one"), std::string::npos) << r.err;
  r = bench({"--camera-path", (d / "a" / "p.json").string(), "--camera-path", (d / "a" / ".." / "a" / "p.json").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("given twice"), std::string::npos) << r.err;
  r = bench({"--camera-path", (d / "a" / "p.json").string()});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_FALSE(fs::exists(theirs));  // the last run's picture of another path
  EXPECT_EQ(fv::test::readFile(mine), "the user's");
  EXPECT_EQ(fv::test::readFile(alike), "the user's too");
  // Ctrl-C once this run has drawn a picture (400 samples: far from done then): the
  // last run's results and pictures stay as they were, and this run's are gone with
  // its staging folder.
  const std::string csv = fv::test::readFile(d / "bench" / "results.csv");
  const fs::path kept = d / "bench" / "images" / "p-0-reference.png";
  ASSERT_TRUE(fs::exists(kept));
  const std::string keptBytes = fv::test::readFile(kept);
  const pid_t pid = fv::test::startTool(
      "fv-bench", {"--model", (d / "iso.ply").string(), "--forest", forest.string(), "--tolerances", "1,2,4", "--samples", "400",
                   "--width", "160", "--height", "120", "--no-meshopt", "-q", "--camera-path", "orbit", "--out", (d / "bench").string()});
  ASSERT_NE(pid, 0);
  const fs::path staged = d / "bench" / ".fv-bench-partial" / "images" / "orbit-0-reference.png";
  fv::test::waitUntil([&] { return fs::exists(staged); });
  EXPECT_TRUE(fs::exists(staged));
  ::kill(pid, SIGINT);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_EQ(fv::test::readFile(d / "bench" / "results.csv"), csv);
  EXPECT_EQ(fv::test::readFile(kept), keptBytes);
  EXPECT_FALSE(fs::exists(theirs));
  EXPECT_FALSE(fs::exists(d / "bench" / ".fv-bench-partial"));
  // The same into an --out that did not exist: none is left (an empty images/ was).
  const pid_t fresh = fv::test::startTool(
      "fv-bench", {"--model", (d / "iso.ply").string(), "--forest", forest.string(), "--tolerances", "1,2,4", "--samples", "400",
                   "--width", "160", "--height", "120", "--no-meshopt", "-q", "--camera-path", "orbit", "--out", (d / "new").string()});
  ASSERT_NE(fresh, 0);
  fv::test::waitUntil([&] { return fs::exists(d / "new" / ".fv-bench-partial" / "images" / "orbit-0-reference.png"); });
  ::kill(fresh, SIGINT);
  ASSERT_EQ(::waitpid(fresh, &status, 0), fresh);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 130);
  EXPECT_FALSE(fs::exists(d / "new"));
  // Not inside a forest: its next build would refuse it for holding them.
  r = runTool("fv-bench", {"--model", (d / "iso.ply").string(), "--forest", forest.string(), "--camera-path", "orbit",
                           "--samples", "1", "--width", "64", "--height", "48", "--no-meshopt", "-q", "--out",
                           (forest / "bench").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("inside the forest"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(forest / "bench"));
}

// A headless run needs no display: EGL gives it a context (here Mesa's software
// device; on a GPU server the GPU), and summary.json says which. Told to use a
// window where there is no display, it fails with one line.
TEST(Render, HeadlessRunsNeedNoDisplay) {
  FV_REQUIRE_GL();
  const std::string gl = fv::test::glTestWindow()->glDescription();
  if (gl.find("(EGL)") == std::string::npos) GTEST_SKIP() << "no EGL context on this machine: " << gl;
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "a", {"assembly", "--triangles", "20000"});
  const char* display = std::getenv("DISPLAY");
  const std::string saved = display ? display : "";
  unsetenv("DISPLAY");
  const auto run = [&](const char* name) {
    return runTool("farvoxels", {"--headless", forest.string(), "--camera-path", "orbit", "--width", "96", "--height", "72",
                                 "--out", (d / name).string(), "--max-frames", "2", "-q"});
  };
  const auto r = run("egl");
  setenv("FARVOXELS_GL", "window", 1);
  const auto w = run("window");
  unsetenv("FARVOXELS_GL");
  if (display) setenv("DISPLAY", saved.c_str(), 1);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto summary = nlohmann::json::parse(fv::test::readFile(d / "egl" / "summary.json"));
  EXPECT_NE(summary["gl"].get<std::string>().find("(EGL)"), std::string::npos) << summary["gl"];
  EXPECT_EQ(summary["frames"].get<int>(), 2);
  EXPECT_EQ(w.status, 1);
  EXPECT_EQ(w.err.find('\n'), w.err.size() - 1) << w.err;
  EXPECT_NE(w.err.find("window"), std::string::npos) << w.err;
}

TEST(Render, BadInputFailsWithOneLine) {
  fv::test::ScratchDir d;
  auto r = runTool("farvoxels", {"--headless", (d / "none.fvf").string(), "--camera-path", "orbit", "--out", (d / "o").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  EXPECT_NE(r.err.find("none.fvf: no such forest"), std::string::npos) << r.err;
  fv::test::writeFile(d / "p.json", "{\"keyframes\": 5}");
  r = runTool("farvoxels", {"--scene", (d / "p.json").string()});
  EXPECT_EQ(r.status, 1);
  r = runTool("farvoxels", {"--headless", (d / "none.fvf").string()});
  EXPECT_EQ(r.status, 1);
  // A model given for its forest: said so, with the command that builds one.
  fv::test::writeFile(d / "part.stl", "solid x\nendsolid x\n");
  r = runTool("farvoxels", {"--headless", (d / "part.stl").string(), "--camera-path", "orbit", "--out", (d / "o").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("part.stl: a file, not a forest (the directory fv-build writes); build one from it with: fv-build"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  // A frame budget with nothing to trade: before anything is opened.
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"--tolerance", "0"},
                                              std::vector<std::string>{"--tolerance", "2", "--max-tolerance", "1"}}) {
    std::vector<std::string> args = {(d / "none.fvf").string(), "--frame-budget", "50"};
    args.insert(args.end(), bad.begin(), bad.end());
    r = runTool("farvoxels", args);
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("tolerance"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  }
}

// A textured model end to end: its texture's colours reach the leaves and the
// voxels, and show on screen (an OBJ grid, red on its left half and blue on its
// right by a 2 x 1 texture, each over a tenth of the model's pixels in its framing
// view, where the far half is the smaller; the same grid untextured shows neither).
TEST(Render, ATexturedModelShowsItsTexture) {
  fv::test::ScratchDir d;
  fv::Image tex(2, 1);
  tex.at(0, 0) = {1, 0, 0, 1};
  tex.at(1, 0) = {0, 0, 1, 1};
  fv::writePng(d / "halves.png", tex);
  fv::test::writeFile(d / "t.mtl", "newmtl t\nmap_Kd -clamp on halves.png\n");
  const int n = 60;
  std::string grid;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double u = double(i) / n, v = double(j) / n;
      grid += "v " + std::to_string(u * 2 - 1) + " " + std::to_string(v * 2 - 1) + " " + std::to_string(0.1 * std::sin(6 * u)) +
              "\nvt " + std::to_string(u) + " " + std::to_string(v) + "\n";
    }
  std::string faces;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i + 1, b = a + 1, c = a + n + 1, e = c + 1;
      const auto corner = [](int k) { return std::to_string(k) + "/" + std::to_string(k); };
      faces += "f " + corner(a) + " " + corner(b) + " " + corner(e) + "\nf " + corner(a) + " " + corner(e) + " " + corner(c) + "\n";
    }
  fv::test::writeFile(d / "t.obj", "mtllib t.mtl\nusemtl t\n" + grid + faces);
  fv::test::writeFile(d / "p.obj", grid + faces);
  fv::ForestBuildOptions o;
  o.params.leafTris = 256;
  o.params.voxels = 1024;
  o.params.rays = 16384;
  for (const char* name : {"t", "p"}) fv::buildForest({d / (std::string(name) + ".obj")}, d / (std::string(name) + ".fvf"), o);
  const auto shares = [&](const std::string& name, const std::string& tolerance) {
    const fs::path png = d / (name + tolerance + ".png");
    const auto r = runTool("farvoxels", {(d / (name + ".fvf")).string(), "--width", "256", "--height", "192", "--tolerance",
                                         tolerance, "--screenshot", png.string()});
    EXPECT_EQ(r.status, 0) << r.err;
    const fv::Image img = fv::readPng(png);
    int red = 0, blue = 0, lit = 0;
    for (const glm::vec4& px : img.pixels) {
      if (px.r + px.g + px.b < 0.35f) continue;  // the background
      ++lit;
      red += px.r > px.b + 0.2f && px.r > px.g + 0.2f;
      blue += px.b > px.r + 0.2f && px.b > px.g + 0.2f;
    }
    return std::array<double, 2>{double(red) / std::max(lit, 1), double(blue) / std::max(lit, 1)};
  };
  for (const char* tolerance : {"1", "6"}) {  // leaves, then mostly voxels
    SCOPED_TRACE(tolerance);
    const auto textured = shares("t", tolerance), plain = shares("p", tolerance);
    EXPECT_GT(textured[0], 0.1) << textured[0] << " " << textured[1];
    EXPECT_GT(textured[1], 0.1) << textured[0] << " " << textured[1];
    EXPECT_LT(plain[0] + plain[1], 0.01);
  }
}

// The window: once its cut has settled and nothing moves it stops drawing the same
// picture again (each frame kept both cores busy, a minimized window spun on the
// event poll), and a TERM still closes it with 130. Needs a display (CI runs the
// tests under xvfb-run). The CPU bound is far from either side: drawing on llvmpipe
// takes most of two cores, a waiting window next to nothing.
TEST(Render, AStillWindowWaitsForInput) {
  const char* display = std::getenv("DISPLAY");
  if (!display || !*display) GTEST_SKIP() << "no display";
  fv::test::ScratchDir d;
  const fs::path forest = buildForest(d, "s", {"scan", "--triangles", "20000"});
  const pid_t pid = fv::test::startTool("farvoxels", {forest.string(), "--width", "320", "--height", "240"});
  ASSERT_NE(pid, 0);
  const auto cpuTicks = [&] {
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    std::string line;
    std::getline(stat, line);
    std::istringstream in(line.substr(line.rfind(')') + 2));  // after the name, which may hold spaces
    std::string field;
    long long utime = 0, stime = 0;
    for (int i = 3; i <= 15 && in >> field; ++i) {
      if (i == 14) utime = std::stoll(field);
      if (i == 15) stime = std::stoll(field);
    }
    return utime + stime;
  };
  const long long hz = ::sysconf(_SC_CLK_TCK);
  // Still within a minute: two seconds in which it used under a fifth of a core.
  bool still = false;
  for (int i = 0; i < 30 && !still; ++i) {
    const long long a = cpuTicks();
    std::this_thread::sleep_for(std::chrono::seconds(2));
    still = cpuTicks() - a < 2 * hz / 5;
  }
  EXPECT_TRUE(still) << "the window kept drawing a settled picture";
  ::kill(pid, SIGTERM);
  int status = 0;
  bool exited = false;
  for (int i = 0; i < 6000 && !(exited = ::waitpid(pid, &status, WNOHANG) == pid); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (!exited) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
  }
  EXPECT_TRUE(exited && WIFEXITED(status) && WEXITSTATUS(status) == 130) << status;
}
