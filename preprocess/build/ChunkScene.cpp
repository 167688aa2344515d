#include <fv/build/ChunkScene.h>

#include <fv/core/Error.h>

#include <glm/geometric.hpp>
#include <tbb/parallel_for.h>

#include <cmath>

namespace fv {
namespace {

struct Piece {
  glm::dvec3 p[3];
  glm::vec2 b[3];
};

// Halves the longest edge until every edge is at most maxEdge (depth-limited).
void cut(const Piece& t, double maxEdge2, int depth, std::vector<Piece>& out) {
  int e = 0;
  double best = -1.0;
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3 d = t.p[(k + 1) % 3] - t.p[k];
    const double l2 = glm::dot(d, d);
    if (l2 > best) best = l2, e = k;
  }
  if (best <= maxEdge2 || depth >= 12) {
    out.push_back(t);
    return;
  }
  const int a = e, b = (e + 1) % 3, c = (e + 2) % 3;
  const glm::dvec3 mp = 0.5 * (t.p[a] + t.p[b]);
  const glm::vec2 mb = 0.5f * (t.b[a] + t.b[b]);
  Piece l = t, r = t;  // same winding: replace b by the midpoint, and a by it
  l.p[b] = mp;
  l.b[b] = mb;
  r.p[a] = mp;
  r.b[a] = mb;
  (void)c;
  cut(l, maxEdge2, depth + 1, out);
  cut(r, maxEdge2, depth + 1, out);
}

}  // namespace

RTCDevice createEmbreeDevice() {
  RTCDevice d = rtcNewDevice("verbose=0");
  if (!d) throw Error("cannot create an Embree device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  return d;
}

ChunkScene::ChunkScene(RTCDevice device, const std::vector<StagedTriangle>& tris, const glm::dvec3& toTree,
                       double maxEdge) {
  mScene = rtcNewScene(device);
  // No RTC_SCENE_FLAG_ROBUST: it halved the sampling rate (bench_sampling), and a
  // ray that slips through a shared edge now and then only misplaces one sample.
  // Medium quality: the cut pieces already have tight boxes; Embree's spatial splits
  // (high quality) on top doubled the BVH time for 10% faster rays, a net loss
  // (fv-build on fv-gen assembly 2M: 28.4 s medium, 32.6 s high).
  rtcSetSceneBuildQuality(mScene, RTC_BUILD_QUALITY_MEDIUM);
  // Pieces in triangle order (deterministic): count, then fill Embree's buffers in
  // place — a list of all pieces first would double the peak memory.
  const double maxEdge2 = maxEdge > 0.0 ? maxEdge * maxEdge : INFINITY;
  auto piecesOf = [&](std::size_t t, std::vector<Piece>& out) {
    out.clear();
    Piece p;
    for (int k = 0; k < 3; ++k) p.p[k] = glm::dvec3(tris[t].p[k][0], tris[t].p[k][1], tris[t].p[k][2]) + toTree;
    p.b[0] = {0.0f, 0.0f};
    p.b[1] = {1.0f, 0.0f};
    p.b[2] = {0.0f, 1.0f};
    cut(p, maxEdge2, 0, out);
  };
  std::vector<std::uint64_t> first(tris.size() + 1, 0);
  tbb::parallel_for(std::size_t(0), tris.size(), [&](std::size_t t) {
    thread_local std::vector<Piece> local;
    piecesOf(t, local);
    first[t + 1] = local.size();
  });
  for (std::size_t t = 0; t < tris.size(); ++t) first[t + 1] += first[t];
  const std::size_t count = static_cast<std::size_t>(first.back());
  mParent.resize(count);
  mBary.resize(count * 3);
  if (count > 0) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, count * 3));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, count));
    if (!vb || !ib) throw Error("Embree could not allocate the chunk's buffers");
    tbb::parallel_for(std::size_t(0), tris.size(), [&](std::size_t t) {
      thread_local std::vector<Piece> local;
      piecesOf(t, local);
      for (std::size_t j = 0; j < local.size(); ++j) {
        const std::size_t q = static_cast<std::size_t>(first[t]) + j;
        mParent[q] = static_cast<std::uint32_t>(t);
        for (int k = 0; k < 3; ++k) {
          for (int a = 0; a < 3; ++a) vb[(q * 3 + k) * 3 + a] = static_cast<float>(local[j].p[k][a]);
          ib[q * 3 + k] = static_cast<unsigned>(q * 3 + k);
          mBary[q * 3 + k] = local[j].b[k];
        }
      }
    });
    rtcCommitGeometry(g);
    rtcAttachGeometry(mScene, g);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(mScene);
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) throw Error("Embree failed to build the chunk's BVH (out of memory?)");
}

ChunkScene::~ChunkScene() {
  if (mScene) rtcReleaseScene(mScene);
}

}  // namespace fv
