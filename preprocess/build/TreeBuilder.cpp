#include <fv/build/TreeBuilder.h>

#include <fv/build/LeafBuilder.h>
#include <fv/build/SahBsp.h>
#include <fv/core/ProcessStats.h>
#include <fv/core/Random.h>
#include <fv/format/Checksum.h>
#include <fv/format/ForestFiles.h>
#include <fv/format/LeafGrid.h>
#include <fv/format/PayloadCompression.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <mutex>

namespace fv {

void TreeStats::add(const TreeStats& o) {
  nodes += o.nodes;
  leaves += o.leaves;
  levels = std::max(levels, o.levels);
  leafTriangles += o.leafTriangles;
  for (int c = 0; c < 3; ++c) voxels[c] += o.voxels[c];
  voxelsRemoved += o.voxelsRemoved;
  rays += o.rays;
  samples += o.samples;
  occluded += o.occluded;
  for (int p = 0; p < 5; ++p) seconds[p] += o.seconds[p];
}

namespace {

constexpr double kBvhCutFraction = 64.0;

// Float bounds that contain the double box.
void storeBounds(const Aabb& b, NodeRecord& r) {
  for (int a = 0; a < 3; ++a) {
    float lo = static_cast<float>(b.lo[a]), hi = static_cast<float>(b.hi[a]);
    if (double(lo) > b.lo[a]) lo = std::nextafter(lo, -INFINITY);
    if (double(hi) < b.hi[a]) hi = std::nextafter(hi, INFINITY);
    r.boundsMin[a] = lo;
    r.boundsMax[a] = hi;
  }
}

Aabb loadBounds(const NodeRecord& r) {
  Aabb b;
  b.lo = glm::dvec3(r.boundsMin[0], r.boundsMin[1], r.boundsMin[2]);
  b.hi = glm::dvec3(r.boundsMax[0], r.boundsMax[1], r.boundsMax[2]);
  return b;
}

struct NodeOutput {
  std::vector<std::uint8_t> payload;
  NodeRecord record{};
  InnerResult inner;  // statistics only (data moved into the payload)
  std::uint64_t leafTriangles = 0;
  double leafSeconds = 0.0;
};

}  // namespace

void buildTree(const std::vector<StagedTriangle>& tris, const glm::dvec3& soupOrigin, std::uint32_t tree,
               const std::filesystem::path& dir, const TreeBuildOptions& opt, Progress& progress, TreeInfo& info,
               TreeStats& stats) {
  const double tStart = wallSeconds();
  // The tree's frame: origin at the chunk's minimum corner.
  Aabb soupBox;
  for (const auto& t : tris)
    for (const auto& p : t.p) soupBox.grow(glm::dvec3(p[0], p[1], p[2]));
  if (tris.empty()) soupBox.lo = soupBox.hi = glm::dvec3(0.0);
  const glm::dvec3 toTree = -soupBox.lo;
  const glm::dvec3 extent = soupBox.extent();
  const double quantStep = leafGridStep(std::max({extent.x, extent.y, extent.z}));
  Aabb rootCell;
  rootCell.lo = glm::dvec3(0.0);
  rootCell.hi = extent;

  RTCDevice device = createEmbreeDevice();
  struct DeviceGuard {
    RTCDevice d;
    ~DeviceGuard() { rtcReleaseDevice(d); }
  } deviceGuard{device};
  // Triangles longer than 1/64 of the chunk are cut for the BVH (ChunkScene.h):
  // fv-build on fv-gen assembly 2M went from 44.2 s to 28.4 s.
  const ChunkScene scene(device, tris, toTree, std::max({extent.x, extent.y, extent.z}) / kBvhCutFraction);
  auto triangle = [&](std::size_t i, glm::dvec3* v) {
    for (int k = 0; k < 3; ++k) v[k] = glm::dvec3(tris[i].p[k][0], tris[i].p[k][1], tris[i].p[k][2]) + toTree;
  };
  BspOptions bo;
  bo.leafTris = opt.params.leafTris;
  const BspTree bsp = buildSahBsp(tris.size(), triangle, rootCell, bo);
  stats.seconds[0] += wallSeconds() - tStart;

  TreeIndex index;
  index.header.origin[0] = soupOrigin.x + soupBox.lo.x;
  index.header.origin[1] = soupOrigin.y + soupBox.lo.y;
  index.header.origin[2] = soupOrigin.z + soupBox.lo.z;
  index.header.quantStep = quantStep;
  index.header.levelCount = bsp.levels;
  index.nodes.resize(bsp.nodes.size());
  TreeWriter writer(dir, tree);

  InnerOptions io;
  io.toTree = toTree;
  io.voxels = opt.params.voxels;
  io.sampler.rays = opt.params.rays;
  io.sampler.thetaMaxDeg = opt.params.thetaMaxDeg;
  io.sampler.occlusion = opt.params.occlusion;
  io.sampler.measureOcclusion = opt.measureOcclusion && opt.params.occlusion;
  const LeafInput leafIn{&tris, toTree, quantStep, opt.strips, opt.leafLevels};

  progress.phase("tree " + std::to_string(tree) + ": " + std::to_string(bsp.nodes.size()) + " nodes",
                 bsp.nodes.size());
  // Inner record boxes get two grid steps of margin, so quantized leaves and
  // rounded children always nest inside their parents.
  auto recordBox = [&](const BspNode& n) {
    Aabb b = n.bounds;
    if (!n.leaf()) {
      b.lo -= glm::dvec3(2.0 * quantStep);
      b.hi += glm::dvec3(2.0 * quantStep);
    }
    return b;
  };
  const std::size_t batch = 16;
  std::vector<NodeOutput> outs;
  for (std::size_t first = 0; first < bsp.nodes.size(); first += batch) {
    if (opt.cancel && opt.cancel->load()) throw BuildCancelled{};
    const std::size_t count = std::min(batch, bsp.nodes.size() - first);
    outs.assign(count, NodeOutput{});
    tbb::parallel_for(std::size_t(0), count, [&](std::size_t k) {
      const std::uint32_t id = static_cast<std::uint32_t>(first + k);
      const BspNode& n = bsp.nodes[id];
      NodeOutput& o = outs[k];
      NodeRecord& r = o.record;
      r.parent = n.parent == ~0u ? kNoNode : n.parent;
      r.child[0] = n.child[0] == ~0u ? kNoNode : n.child[0];
      r.child[1] = n.child[1] == ~0u ? kNoNode : n.child[1];
      r.level = static_cast<std::uint16_t>(n.level);
      const std::uint64_t seed = seedFor(opt.params.seed, tree, n.path);
      if (n.leaf()) {
        const double t0 = wallSeconds();
        LeafResult leaf = buildLeaf(leafIn, bsp.leafRefs.data() + n.leafRefBegin, n.leafRefCount, n.cell);
        if (leaf.data.positions.empty()) leaf.bounds = n.bounds;  // nothing survived: keep a valid box
        std::uint16_t flags = 0;
        o.payload = encodeLeaf(leaf.data, &flags);
        setLeafCounts(r, leaf.data, flags);
        o.leafTriangles = leaf.data.triangles;
        storeBounds(leaf.bounds, r);
        o.leafSeconds = wallSeconds() - t0;
      } else {
        const Aabb box = recordBox(n);
        storeBounds(box, r);
        o.inner = buildInner(scene, tris, n.bounds, loadBounds(r), io, seed);
        o.payload = encodeInner(o.inner.data);
        r.voxelSize = static_cast<float>(o.inner.voxelSize);
        r.count[0] = static_cast<std::uint32_t>(o.inner.data.k1a.size());
        r.count[1] = static_cast<std::uint32_t>(o.inner.data.k1b.size());
        r.count[2] = static_cast<std::uint32_t>(o.inner.data.k2.size());
        o.inner.data = InnerData{};
      }
      if (opt.compression > 0) {
        std::uint16_t how = 0;
        if (std::vector<std::uint8_t> z = compressPayload(r, o.payload, opt.compression, &how); !z.empty()) {
          o.payload = std::move(z);
          r.flags |= how;
        }
      }
      r.payloadBytes = static_cast<std::uint32_t>(o.payload.size());
      r.payloadCrc = crc32c(o.payload.data(), o.payload.size());
      progress.advance();
    });
    const double tw = wallSeconds();
    for (std::size_t k = 0; k < count; ++k) {
      NodeOutput& o = outs[k];
      o.record.payloadOffset = writer.append(o.payload);
      index.nodes[first + k] = o.record;
      if (o.record.flags & kNodeLeaf) {
        ++stats.leaves;
        stats.leafTriangles += o.leafTriangles;
        stats.seconds[3] += o.leafSeconds;
      } else {
        for (int c = 0; c < 3; ++c) stats.voxels[c] += o.record.count[c];
        stats.voxelsRemoved += o.inner.voxelsRemoved;
        stats.rays += o.inner.rays;
        stats.samples += o.inner.samples;
        stats.occluded += o.inner.occluded;
        stats.seconds[1] += o.inner.samplingSeconds;
        stats.seconds[2] += o.inner.fittingSeconds;
      }
    }
    stats.seconds[4] += wallSeconds() - tw;
  }
  const double tw = wallSeconds();
  writer.finish(index, info);
  stats.seconds[4] += wallSeconds() - tw;
  progress.done();

  stats.nodes += static_cast<std::uint32_t>(bsp.nodes.size());
  stats.levels = std::max(stats.levels, bsp.levels);
  info.origin = glm::dvec3(index.header.origin[0], index.header.origin[1], index.header.origin[2]);
  info.boundsMin = info.origin;
  info.boundsMax = info.origin + extent;
  info.nodes = static_cast<std::uint32_t>(bsp.nodes.size());
  info.levels = bsp.levels;
  info.quantStep = quantStep;
  info.leaves = 0;
  info.triangles = 0;
  for (const auto& r : index.nodes) {
    if (r.flags & kNodeLeaf) {
      ++info.leaves;
      info.triangles += r.count[3];
    } else {
      for (int c = 0; c < 3; ++c) info.voxels[c] += r.count[c];
    }
  }
}

}  // namespace fv
