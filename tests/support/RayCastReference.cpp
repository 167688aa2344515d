#include "RayCastReference.h"

#include <fv/core/Error.h>
#include <fv/core/ProcessStats.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>

#include <embree3/rtcore.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <limits>

namespace fv {

struct RayCastReference::Impl {
  const std::vector<StagedTriangle>& soup;
  glm::dvec3 origin;
  glm::dvec3 center{0.0};  // the triangles' bounding sphere, relative to `origin`
  double radius = 0.0;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::unique_ptr<tbb::global_control> limit;

  Impl(const std::vector<StagedTriangle>& s, const glm::dvec3& o) : soup(s), origin(o) {}
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

RayCastReference::RayCastReference(const std::vector<StagedTriangle>& soup, const glm::dvec3& origin, int threads)
    : mImpl(std::make_unique<Impl>(soup, origin)) {
  if (threads > 0)
    mImpl->limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  mImpl->device = rtcNewDevice(nullptr);
  if (!mImpl->device) throw Error("Embree device creation failed");
  mImpl->scene = rtcNewScene(mImpl->device);
  rtcSetSceneBuildQuality(mImpl->scene, RTC_BUILD_QUALITY_HIGH);
  if (!soup.empty()) {
    RTCGeometry geom = rtcNewGeometry(mImpl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), soup.size() * 3));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), soup.size()));
    glm::dvec3 lo(std::numeric_limits<double>::max()), hi(std::numeric_limits<double>::lowest());
    for (std::size_t t = 0; t < soup.size(); ++t) {
      std::memcpy(vb + t * 9, soup[t].p, 36);
      for (int k = 0; k < 3; ++k) {
        const glm::dvec3 p(soup[t].p[k][0], soup[t].p[k][1], soup[t].p[k][2]);
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
      }
      ib[t * 3] = unsigned(t * 3);
      ib[t * 3 + 1] = unsigned(t * 3 + 1);
      ib[t * 3 + 2] = unsigned(t * 3 + 2);
    }
    mImpl->center = (lo + hi) * 0.5;
    mImpl->radius = glm::length(hi - lo) * 0.5;
    rtcCommitGeometry(geom);
    rtcAttachGeometry(mImpl->scene, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(mImpl->scene);
}

RayCastReference::~RayCastReference() = default;

std::uint64_t RayCastReference::Visible::triangles() const {
  return static_cast<std::uint64_t>(std::count(seen.begin(), seen.end(), std::uint8_t(1)));
}

Image RayCastReference::render(const View& view, const Lighting& lighting, int ss, Visible* visible) const {
  const double t0 = wallSeconds();
  Image out(view.width, view.height);
  // Embree takes no ray origin beyond about 1.8e18 (and float loses the model long
  // before): a ray starts where it enters a sphere around the model, found in
  // double, which changes no hit; one that passes the sphere hits nothing.
  const glm::dvec3 eyeRel = view.eye - mImpl->origin, toCenter = mImpl->center - eyeRel;
  // Further than kMostTimesItsSize times its size a direction's rounding alone
  // misses the model by more than the model: nothing there to resolve.
  const double distance = safeLength(toCenter);
  const bool resolvable = distance <= kMostTimesItsSize * std::max(mImpl->radius, 1e-300);
  const double reach = 2.0 * mImpl->radius + 1e-12 * distance;  // and the direction's rounding
  auto skipTo = [&](const glm::dvec3& d) {
    const double along = glm::dot(toCenter, d), off = safeLength(glm::cross(toCenter, d));
    if (!resolvable || off > reach || along < -reach) return -1.0;  // misses
    return std::max(0.0, along - reach);
  };
  const auto& soup = mImpl->soup;
  const int perPixel = ss * ss;
  std::atomic<std::uint64_t> covered{0};
  if (visible) visible->seen.assign(soup.size(), 0);
  tbb::parallel_for(0, view.height, [&](int y) {
    std::uint64_t rowCovered = 0;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    for (int x = 0; x < view.width; ++x) {
      glm::vec4 sum(0.0f);
      // One packet of up to 16 rays per pixel (4x4 supersampling): coherent.
      for (int base = 0; base < perPixel; base += 16) {
        RTCRayHit16 rh;
        int valid[16];
        glm::vec3 dirs[16];
        for (int k = 0; k < 16; ++k) {
          const int s = base + k;
          valid[k] = s < perPixel ? -1 : 0;
          const int sx = s % ss, sy = s / ss;
          const glm::dvec3 dd = view.rayDirection(x + (sx + 0.5) / ss, y + (sy + 0.5) / ss);
          double skip = skipTo(dd);
          if (skip < 0.0) {
            skip = 0.0;
            if (s < perPixel) sum += glm::vec4(lighting.background, 0.0f);
            valid[k] = 0;
          }
          const glm::vec3 d(dd), org(eyeRel + dd * skip);
          dirs[k] = d;
          rh.ray.org_x[k] = org.x;
          rh.ray.org_y[k] = org.y;
          rh.ray.org_z[k] = org.z;
          rh.ray.dir_x[k] = d.x;
          rh.ray.dir_y[k] = d.y;
          rh.ray.dir_z[k] = d.z;
          rh.ray.tnear[k] = static_cast<float>(std::max(0.0, view.zNear - skip));
          rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
          rh.ray.mask[k] = 0xFFFFFFFFu;
          rh.ray.flags[k] = 0;
          rh.ray.time[k] = 0.0f;
          rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
          rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect16(valid, mImpl->scene, &ctx, &rh);
        for (int k = 0; k < 16; ++k) {
          if (!valid[k]) continue;
          if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
            sum += glm::vec4(lighting.background, 0.0f);
            continue;
          }
          if (visible) {
            // Rows run in parallel: the same byte may be set by two at once.
            std::atomic_ref<std::uint8_t>(visible->seen[rh.hit.primID[k]]).store(1, std::memory_order_relaxed);
            ++rowCovered;
          }
          const StagedTriangle& t = soup[rh.hit.primID[k]];
          const float u = rh.hit.u[k], v = rh.hit.v[k], w = 1.0f - u - v;
          glm::vec3 n = w * octDecode(t.n[0]) + u * octDecode(t.n[1]) + v * octDecode(t.n[2]);
          const float nl = glm::length(n);
          n = nl > 0.0f ? n / nl : glm::vec3(0, 0, 1);
          const glm::vec3 ng(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k]);
          if (glm::dot(ng, dirs[k]) > 0.0f) n = -n;  // back face: two-sided lighting
          glm::vec3 albedo(0.0f);
          for (int c = 0; c < 3; ++c)
            albedo[c] = (w * rgbaChannel(t.c[0], c) + u * rgbaChannel(t.c[1], c) + v * rgbaChannel(t.c[2], c)) / 255.0f;
          sum += glm::vec4(shadeLambert(albedo, n, -dirs[k], lighting), 1.0f);
        }
      }
      out.at(x, y) = sum / float(perPixel);
    }
    covered += rowCovered;
  });
  if (visible) visible->coveredSamples = covered.load();
  const double dt = wallSeconds() - t0;
  mLastRate = dt > 0 ? double(view.width) * view.height * perPixel / dt : 0.0;
  return out;
}

}  // namespace fv
