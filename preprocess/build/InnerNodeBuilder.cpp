#include <fv/build/InnerNodeBuilder.h>

#include <fv/build/SahBsp.h>
#include <fv/build/VoxelGrid.h>
#include <fv/core/ProcessStats.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace fv {
namespace {

std::uint32_t rgba(const glm::vec3& c) { return packRgba(unitToByte(c.r), unitToByte(c.g), unitToByte(c.b), 255); }

void quantize(const glm::dvec3& p, const Aabb& box, std::uint16_t q[3]) {
  const glm::dvec3 e = box.extent();
  for (int a = 0; a < 3; ++a) {
    const double t = e[a] > 0.0 ? (p[a] - box.lo[a]) / e[a] : 0.0;
    q[a] = static_cast<std::uint16_t>(std::lround(std::clamp(t, 0.0, 1.0) * 65535.0));
  }
}

}  // namespace

glm::dvec3 dequantizeVoxel(const std::uint16_t q[3], const Aabb& box) {
  const glm::dvec3 e = box.extent();
  return box.lo + glm::dvec3(q[0], q[1], q[2]) / 65535.0 * e;
}

InnerResult buildInner(const ChunkScene& scene, const std::vector<StagedTriangle>& tris, const Aabb& box,
                       const Aabb& recordBox, const InnerOptions& opt, std::uint64_t seed) {
  InnerResult r;
  const VoxelGrid grid = VoxelGrid::fit(box, opt.voxels);
  r.voxelSize = grid.side;

  const double t0 = wallSeconds();
  std::vector<Sample> samples;
  SamplingStats stats;
  sampleNode(scene, tris, opt.toTree, box, grid, opt.sampler, seed, samples, stats);
  r.rays = stats.rays;
  r.samples = stats.samples;
  r.occluded = stats.occluded;
  const double t1 = wallSeconds();

  // Counting sort by voxel.
  const std::size_t cells = static_cast<std::size_t>(grid.cells());
  std::vector<std::uint32_t> start(cells + 1, 0);
  for (const Sample& s : samples) ++start[s.voxel + 1];
  for (std::size_t i = 0; i < cells; ++i) start[i + 1] += start[i];
  std::vector<Sample> sorted(samples.size());
  {
    std::vector<std::uint32_t> at(start.begin(), start.end() - 1);
    for (const Sample& s : samples) sorted[at[s.voxel]++] = s;
  }
  std::vector<Sample>().swap(samples);
  std::vector<std::uint32_t> occupied;
  for (std::size_t v = 0; v < cells; ++v)
    if (start[v + 1] > start[v]) occupied.push_back(static_cast<std::uint32_t>(v));

  if (opt.sampler.measureOcclusion) {
    std::vector<std::uint8_t> seen(cells, 0);
    for (std::uint32_t v : occupied) seen[v] = 1;
    for (std::uint32_t v : stats.unoccludedVoxels)
      if (!seen[v]) {
        seen[v] = 1;
        ++r.voxelsRemoved;
      }
  }

  const std::vector<glm::vec3> lights = fitLights(opt.fit.lights, seed);
  std::vector<VoxelFit> fits(occupied.size());
  tbb::parallel_for(std::size_t(0), occupied.size(), [&](std::size_t i) {
    const std::uint32_t v = occupied[i];
    fits[i] = fitVoxel(sorted.data() + start[v], start[v + 1] - start[v], lights, opt.fit, seed ^ (std::uint64_t(v) << 20));
  });

  // Morton order of the voxel cells within each class.
  Aabb cellFrame;
  cellFrame.lo = glm::dvec3(0.0);
  cellFrame.hi = glm::dvec3(grid.n[0], grid.n[1], grid.n[2]);
  std::vector<std::pair<std::uint64_t, std::size_t>> order(occupied.size());
  for (std::size_t i = 0; i < occupied.size(); ++i)
    order[i] = {mortonCode(glm::dvec3(grid.unlinear(occupied[i])) + 0.5, cellFrame), i};
  std::sort(order.begin(), order.end());
  for (const auto& [code, i] : order) {
    const VoxelFit& f = fits[i];
    if (f.cls == 2) {
      K2Voxel vx;
      quantize(f.position, recordBox, vx.pos);
      for (int k = 0; k < 6; ++k) {
        vx.normal[k] = octEncode(f.k2.normal[k]);
        vx.color[k] = rgba(f.k2.color[k]);
      }
      r.data.k2.push_back(vx);
    } else {
      K1Voxel vx;
      quantize(f.position, recordBox, vx.pos);
      vx.normal = octEncode(f.k1.normal);
      vx.front = rgba(f.k1.front);
      vx.back = rgba(f.k1.back);
      (f.cls == 0 ? r.data.k1a : r.data.k1b).push_back(vx);
    }
  }
  r.samplingSeconds = t1 - t0;
  r.fittingSeconds = wallSeconds() - t1;
  return r;
}

}  // namespace fv
