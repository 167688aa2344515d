#pragma once
// The renderer's tuning flags, shared by farvoxels, fv-bench and bench_render: one
// name, range, default and help text for each, and one place that hands them to the
// frame driver. Header-only, for the executables (they link CLI11; fv_app does not).

#include "FrameDriver.h"

#include <fv/core/CommandLine.h>

#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>

namespace fv {

struct RendererFlags {
  std::string splats = "compute";
  double computeSplatMaxPx = RendererOptions{}.computeSplatMaxPx;
  double splatScale = RendererOptions{}.splatScale;
  bool noHoleFill = false;
  bool cullBackFaces = false;
  bool noClusterCulling = false;
  float leafLodError = RendererOptions{}.leafLodError;
  float leafLodEdge = RendererOptions{}.leafLodEdge;
  std::uint32_t queryBatch = RendererOptions{}.queryBatch;
  int prefetchLevels = DriverOptions{}.prefetchLevels;

  void add(CLI::App& app) {
    app.add_option("--splats", splats, "voxel splat path")->check(CLI::IsMember({"compute", "points"}));
    app.add_option("--compute-splat-max", computeSplatMaxPx,
                   "compute splats for voxels up to this projected size, GL_POINTS above, px")
        ->check(CLI::Range(0.0, 1e6));
    app.add_option("--splat-scale", splatScale, "splat diameter over the projected voxel side")->check(CLI::Range(0.25, 4.0));
    app.add_flag("--no-hole-fill", noHoleFill, "compute splats: leave one-pixel holes and specks between splats unfilled");
    app.add_flag("--cull-backfaces", cullBackFaces,
                 "do not draw leaf triangles facing away (closed models seen from outside only: open sheets lose their back)");
    app.add_flag("--no-cluster-culling", noClusterCulling,
                 "draw every triangle and voxel of the cut's nodes, also the clusters of them the depth buffer hides");
    app.add_option("--leaf-lod-error", leafLodError,
                   "a leaf's coarser level may deviate from it by this share of the tolerance on screen; 0: leaves as they are")
        ->check(CLI::Range(0.0, 4.0));
    app.add_option("--leaf-lod-edge", leafLodEdge,
                   "a leaf's coarser level may have triangles of at most this mean edge on screen, in tolerances")
        ->check(CLI::Range(0.0, 100.0));
    app.add_option("--query-batch", queryBatch,
                   "ask about an occlusion query the driver has not flushed only once this many primitives were drawn since "
                   "the last flush; 0: after every node")
        ->check(fv::cli::range(0, 4294967295.0));
    app.add_option("--prefetch-levels", prefetchLevels,
                   "levels below a missing child to fetch ahead as well; 0: only the missing children (the paper)")
        ->check(CLI::Range(0, 8));
  }

  void apply(DriverOptions& o) const {
    o.prefetchLevels = prefetchLevels;
    RendererOptions& r = o.renderer;
    r.splats = splats == "points" ? SplatPath::Points : SplatPath::Compute;
    r.computeSplatMaxPx = static_cast<float>(computeSplatMaxPx);
    r.splatScale = static_cast<float>(splatScale);
    r.fillHoles = !noHoleFill;
    r.cullBackFaces = cullBackFaces;
    r.clusterCulling = !noClusterCulling;
    r.leafLodError = leafLodError;
    r.leafLodEdge = leafLodEdge;
    r.queryBatch = queryBatch;
  }
};

}  // namespace fv
