#include <fv/build/Sampler.h>

#include <fv/core/Random.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace fv {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr std::uint32_t kRaysPerEye = 2048;

double distanceToBox(const glm::dvec3& p, const Aabb& b) {
  const glm::dvec3 d = glm::max(glm::max(b.lo - p, p - b.hi), glm::dvec3(0.0));
  return glm::length(d);
}

// Ray-box slab test; false when the ray misses.
bool slab(const glm::dvec3& o, const glm::dvec3& d, const Aabb& b, double* t0, double* t1) {
  double lo = 0.0, hi = INFINITY;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < b.lo[a] || o[a] > b.hi[a]) return false;
      continue;
    }
    const double inv = 1.0 / d[a];
    double ta = (b.lo[a] - o[a]) * inv, tb = (b.hi[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    lo = std::max(lo, ta);
    hi = std::min(hi, tb);
    if (lo > hi) return false;
  }
  *t0 = lo;
  *t1 = hi;
  return true;
}

struct PendingRay {
  glm::dvec3 dir;
  double tEnter, tExit;
};

struct EyeOutput {
  std::vector<Sample> samples;
  std::vector<std::uint32_t> unoccluded;
  std::uint64_t rays = 0, occluded = 0, misses = 0;
};

class EyeTracer {
 public:
  EyeTracer(const ChunkScene& scene, const std::vector<StagedTriangle>& tris, const glm::dvec3& toTree,
            const VoxelGrid& grid, const SamplerOptions& o)
      : mScene(scene), mTris(tris), mToTree(toTree), mGrid(grid), mOpt(o) {}

  void trace(const glm::dvec3& eye, const std::vector<PendingRay>& rays, bool fromEntry, EyeOutput& out,
             std::vector<PendingRay>* occludedRays) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    // Rays here are sparser than triangles, so a packet's rays part ways in the BVH;
    // Embree's incoherent mode measured 1.25x faster than coherent (bench_sampling).
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    for (std::size_t base = 0; base < rays.size(); base += 16) {
      const std::size_t count = std::min<std::size_t>(16, rays.size() - base);
      alignas(64) RTCRayHit16 rh;
      alignas(64) int valid[16];
      std::uint32_t occludedMask = 0;
      for (std::size_t k = 0; k < 16; ++k) {
        const bool on = k < count;
        valid[k] = on ? -1 : 0;
        const PendingRay& r = rays[base + (on ? k : 0)];
        rh.ray.org_x[k] = static_cast<float>(eye.x);
        rh.ray.org_y[k] = static_cast<float>(eye.y);
        rh.ray.org_z[k] = static_cast<float>(eye.z);
        rh.ray.dir_x[k] = static_cast<float>(r.dir.x);
        rh.ray.dir_y[k] = static_cast<float>(r.dir.y);
        rh.ray.dir_z[k] = static_cast<float>(r.dir.z);
        rh.ray.tnear[k] = static_cast<float>(fromEntry || !mOpt.occlusion ? r.tEnter * (1.0 - 1e-6) : 0.0);
        rh.ray.tfar[k] = static_cast<float>(r.tExit * (1.0 + 1e-6));
        rh.ray.mask[k] = 0xFFFFFFFFu;
        rh.ray.flags[k] = 0;
        rh.ray.time[k] = 0.0f;
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
      }
      if (!fromEntry && mOpt.occlusion) {
        // Occluded before B? An any-hit query over [0, B's entry] answers it cheaply;
        // only the rays that get through look for their closest hit inside B
        // (10% faster than one closest-hit query over [0, B's exit]).
        alignas(64) RTCRay16 shadow;
        for (std::size_t k = 0; k < 16; ++k) {
          shadow.org_x[k] = rh.ray.org_x[k]; shadow.org_y[k] = rh.ray.org_y[k]; shadow.org_z[k] = rh.ray.org_z[k];
          shadow.dir_x[k] = rh.ray.dir_x[k]; shadow.dir_y[k] = rh.ray.dir_y[k]; shadow.dir_z[k] = rh.ray.dir_z[k];
          shadow.tnear[k] = 0.0f;
          shadow.tfar[k] = static_cast<float>(rays[base + (k < count ? k : 0)].tEnter * (1.0 - 1e-6));
          shadow.mask[k] = 0xFFFFFFFFu; shadow.flags[k] = 0; shadow.time[k] = 0.0f;
        }
        rtcOccluded16(valid, mScene.scene(), &ctx, &shadow);
        for (std::size_t k = 0; k < count; ++k) {
          if (shadow.tfar[k] < 0.0f) { valid[k] = 0; occludedMask |= 1u << k; }
          else rh.ray.tnear[k] = static_cast<float>(rays[base + k].tEnter * (1.0 - 1e-6));
        }
      }
      rtcIntersect16(valid, mScene.scene(), &ctx, &rh);
      for (std::size_t k = 0; k < count; ++k) {
        const PendingRay& r = rays[base + k];
        if (!fromEntry) ++out.rays;
        if (occludedMask & (1u << k)) {
          ++out.occluded;
          if (occludedRays) occludedRays->push_back(r);
          continue;
        }
        if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
          if (!fromEntry) ++out.misses;
          continue;
        }
        const double t = rh.ray.tfar[k];
        if (t < r.tEnter * (1.0 - 1e-6)) {  // something outside B is in the way
          ++out.occluded;
          if (occludedRays) occludedRays->push_back(r);
          continue;
        }
        const SceneHit h = mScene.resolve(rh.hit.primID[k], rh.hit.u[k], rh.hit.v[k]);
        const StagedTriangle& tri = mTris[h.triangle];
        const double w = h.w, u = h.u, v = h.v;
        glm::dvec3 p(0.0);
        for (int q = 0; q < 3; ++q)
          p += (q == 0 ? w : q == 1 ? u : v) * (glm::dvec3(tri.p[q][0], tri.p[q][1], tri.p[q][2]) + mToTree);
        const std::uint32_t cell = mGrid.linear(mGrid.cellOf(p));
        if (fromEntry) {
          out.unoccluded.push_back(cell);
          continue;
        }
        glm::vec3 n = float(w) * octDecode(tri.n[0]) + float(u) * octDecode(tri.n[1]) + float(v) * octDecode(tri.n[2]);
        const float nl = glm::length(n);
        n = nl > 0.0f ? n / nl : glm::vec3(0, 0, 1);
        const glm::vec3 ng(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k]);
        const glm::vec3 d(r.dir);
        const bool front = glm::dot(ng, d) < 0.0f;
        if (!front) n = -n;  // two-sided: what the viewer sees faces it
        Sample s;
        s.voxel = cell;
        for (int a = 0; a < 3; ++a) {
          s.p[a] = static_cast<float>(p[a]);
          s.o[a] = n[a];
          s.d[a] = d[a];
          s.c[a] = (float(w) * rgbaChannel(tri.c[0], a) + float(u) * rgbaChannel(tri.c[1], a) +
                    float(v) * rgbaChannel(tri.c[2], a)) / 255.0f;
        }
        s.front = front ? 1u : 0u;
        out.samples.push_back(s);
      }
    }
  }

 private:
  const ChunkScene& mScene;
  const std::vector<StagedTriangle>& mTris;
  glm::dvec3 mToTree;
  const VoxelGrid& mGrid;
  const SamplerOptions& mOpt;
};

}  // namespace

double minViewDistance(const VoxelGrid& grid, double thetaMaxDeg) {
  return grid.voxelRadius() / std::tan(thetaMaxDeg * 0.5 * kPi / 180.0);
}

void sampleNode(const ChunkScene& scene, const std::vector<StagedTriangle>& tris, const glm::dvec3& toTree,
                const Aabb& nodeBox, const VoxelGrid& grid, const SamplerOptions& o, std::uint64_t seed,
                std::vector<Sample>& out, SamplingStats& stats) {
  out.clear();
  // Rays are clipped to B padded by a millionth of its size: a flat model has boxes of
  // zero thickness, where every ray would enter and leave B at the same t and be
  // thrown away, leaving the node without voxels. Hits stay in B's cells (cellOf clamps).
  Aabb box = nodeBox;
  {
    const glm::dvec3 e = box.extent();
    const double pad = 1e-6 * std::max({e.x, e.y, e.z, 1e-30});
    box.lo -= glm::dvec3(pad);
    box.hi += glm::dvec3(pad);
  }
  const double dmin = minViewDistance(grid, o.thetaMaxDeg);
  const glm::dvec3 c = box.center();
  const double radius = 0.5 * glm::length(box.extent());
  // 2048 rays per viewpoint: 128 viewpoints at the paper's 262144 rays.
  const int eyes = static_cast<int>(std::clamp<std::uint32_t>(o.rays / kRaysPerEye, 8, 4096));
  const std::uint32_t perEye = std::max<std::uint32_t>(16, o.rays / static_cast<std::uint32_t>(eyes));
  Rng rng(seed, 0x5A3D);
  // A random rotation of a spherical Fibonacci set: even coverage of directions.
  const glm::dquat rot = glm::normalize(glm::dquat(rng.uniformD(-1, 1), rng.uniformD(-1, 1), rng.uniformD(-1, 1), rng.uniformD(-1, 1)));
  std::vector<EyeOutput> outs(static_cast<std::size_t>(eyes));

  tbb::parallel_for(0, eyes, [&](int e) {
    Rng er(seed, 1000 + static_cast<std::uint64_t>(e));
    const double z = 1.0 - (2.0 * e + 1.0) / eyes;
    const double phi = e * kPi * (3.0 - std::sqrt(5.0));
    const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
    const glm::dvec3 omega = rot * glm::dvec3(s * std::cos(phi), s * std::sin(phi), z);
    // The viewpoint: along omega from the centre, at distance d_min from the box.
    double lo = 0.0, hi = radius + dmin + 1e-9;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (distanceToBox(c + mid * omega, box) < dmin ? lo : hi) = mid;
    }
    const glm::dvec3 eye = c + hi * omega;
    const glm::dvec3 f = glm::normalize(c - eye);
    const glm::dvec3 u = glm::normalize(std::fabs(f.z) < 0.9 ? glm::cross(f, glm::dvec3(0, 0, 1)) : glm::cross(f, glm::dvec3(1, 0, 0)));
    const glm::dvec3 v = glm::cross(u, f);
    // The image rectangle (tangent units) that holds the box's projection.
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (int k = 0; k < 8; ++k) {
      const glm::dvec3 q((k & 1) ? box.hi.x : box.lo.x, (k & 2) ? box.hi.y : box.lo.y, (k & 4) ? box.hi.z : box.lo.z);
      const glm::dvec3 r = q - eye;
      const double depth = std::max(1e-12, glm::dot(r, f));
      x0 = std::min(x0, glm::dot(r, u) / depth);
      x1 = std::max(x1, glm::dot(r, u) / depth);
      y0 = std::min(y0, glm::dot(r, v) / depth);
      y1 = std::max(y1, glm::dot(r, v) / depth);
    }
    // How much of the rectangle the box covers, so that about perEye rays hit it.
    int covered = 0;
    double t0, t1;
    for (int j = 0; j < 16; ++j)
      for (int i = 0; i < 16; ++i)
        covered += slab(eye, glm::normalize(f + (x0 + (i + 0.5) / 16 * (x1 - x0)) * u + (y0 + (j + 0.5) / 16 * (y1 - y0)) * v), box, &t0, &t1);
    const double coverage = std::max(covered, 8) / 256.0;
    const int g = std::max(4, static_cast<int>(std::ceil(std::sqrt(perEye / coverage))));
    std::vector<PendingRay> rays;
    rays.reserve(static_cast<std::size_t>(perEye * 1.2) + 16);
    // Jittered grid in 4x4 tiles: each packet of 16 is a tight bundle.
    for (int ty = 0; ty < g; ty += 4)
      for (int tx = 0; tx < g; tx += 4)
        for (int j = ty; j < std::min(g, ty + 4); ++j)
          for (int i = tx; i < std::min(g, tx + 4); ++i) {
            const double x = x0 + (i + er.uniformD()) / g * (x1 - x0), y = y0 + (j + er.uniformD()) / g * (y1 - y0);
            const glm::dvec3 dir = glm::normalize(f + x * u + y * v);
            if (slab(eye, dir, box, &t0, &t1) && t1 > t0) rays.push_back({dir, t0, t1});
          }
    EyeTracer tracer(scene, tris, toTree, grid, o);
    std::vector<PendingRay> occluded;
    tracer.trace(eye, rays, false, outs[static_cast<std::size_t>(e)], o.measureOcclusion ? &occluded : nullptr);
    // Without occlusion every ray already starts at B and none is occluded.
    if (o.measureOcclusion && o.occlusion) tracer.trace(eye, occluded, true, outs[static_cast<std::size_t>(e)], nullptr);
  });

  std::size_t total = 0;
  for (const auto& eo : outs) total += eo.samples.size();
  out.reserve(total);
  for (auto& eo : outs) {
    out.insert(out.end(), eo.samples.begin(), eo.samples.end());
    stats.rays += eo.rays;
    stats.occluded += eo.occluded;
    stats.misses += eo.misses;
    stats.unoccludedVoxels.insert(stats.unoccludedVoxels.end(), eo.unoccluded.begin(), eo.unoccluded.end());
  }
  stats.samples += out.size();
}

}  // namespace fv
