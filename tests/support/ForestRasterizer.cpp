#include "ForestRasterizer.h"

#include <fv/format/Color.h>
#include <fv/format/LeafGrid.h>
#include <fv/format/Octahedral.h>
#include <fv/format/PayloadCodec.h>
#include <fv/format/VoxelShader.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace fv {
namespace {

struct Frame {
  const View& view;
  glm::dvec3 fwd, right, up;
  double focal;  // pixels per unit at distance 1
  Image& image;
  std::vector<float>& depth;

  bool project(const glm::dvec3& p, double* x, double* y, double* z) const {
    const glm::dvec3 r = p - view.eye;
    *z = glm::dot(r, fwd);
    if (*z <= 1e-9) return false;
    *x = view.width * 0.5 + focal * glm::dot(r, right) / *z;
    *y = view.height * 0.5 - focal * glm::dot(r, up) / *z;
    return true;
  }
  void plot(int x, int y, float z, const glm::vec3& c) {
    if (x < 0 || y < 0 || x >= view.width || y >= view.height) return;
    float& d = depth[std::size_t(y) * view.width + x];
    if (z >= d) return;
    d = z;
    image.at(x, y) = glm::vec4(c, 1.0f);
  }
};

glm::vec3 unpackColor(std::uint32_t c) {
  return glm::vec3(rgbaChannel(c, 0), rgbaChannel(c, 1), rgbaChannel(c, 2)) / 255.0f;
}

void drawVoxels(Frame& f, const NodeRecord& r, const std::uint8_t* bytes, const glm::dvec3& origin, const Lighting& l,
                const RasterOptions& o, RasterStats& st) {
  InnerView v;
  if (!validateInnerPayload(r, bytes, rawPayloadBytes(r), &v).empty()) return;
  const glm::dvec3 lo = origin + glm::dvec3(r.boundsMin[0], r.boundsMin[1], r.boundsMin[2]);
  const glm::dvec3 ext = glm::dvec3(r.boundsMax[0], r.boundsMax[1], r.boundsMax[2]) -
                         glm::dvec3(r.boundsMin[0], r.boundsMin[1], r.boundsMin[2]);
  for (int c = 0; c < 3; ++c) {
    if (o.onlyClass >= 0 && o.onlyClass != c) continue;
    const VoxelStreams& s = v.cls[c];
    for (std::uint32_t i = 0; i < s.count; ++i) {
      std::uint16_t q[3];
      std::memcpy(q, bytes + s.positionsOffset + std::size_t(i) * 6, 6);
      const glm::dvec3 p = lo + glm::dvec3(q[0], q[1], q[2]) / 65535.0 * ext;
      const glm::vec3 d(glm::normalize(p - f.view.eye));
      glm::vec3 albedo, n;
      if (c == 2) {
        K2Shader k;
        for (int k6 = 0; k6 < 6; ++k6) {
          std::uint32_t nn, cc;
          std::memcpy(&nn, bytes + s.normalsOffset + (std::size_t(i) * 6 + k6) * 4, 4);
          std::memcpy(&cc, bytes + s.frontOffset + (std::size_t(i) * 6 + k6) * 4, 4);
          k.normal[k6] = octDecode(nn);
          k.color[k6] = unpackColor(cc);
        }
        evalK2(k, d, &albedo, &n);
      } else {
        K1Shader k;
        std::uint32_t nn, fr, bk;
        std::memcpy(&nn, bytes + s.normalsOffset + std::size_t(i) * 4, 4);
        std::memcpy(&fr, bytes + s.frontOffset + std::size_t(i) * 4, 4);
        std::memcpy(&bk, bytes + s.backOffset + std::size_t(i) * 4, 4);
        k.normal = octDecode(nn);
        k.front = unpackColor(fr);
        k.back = unpackColor(bk);
        evalK1(k, d, &albedo, &n);
      }
      glm::vec3 color = shadeLambert(albedo, n, -d, l);
      if (o.classColors) color = c == 2 ? glm::vec3(0.9f, 0.15f, 0.1f) : glm::vec3(0.95f, 0.85f, 0.2f);
      double x, y, z;
      if (!f.project(p, &x, &y, &z)) continue;
      const double size = std::max(1.0, r.voxelSize * f.focal / z);
      const int x0 = static_cast<int>(std::floor(x - size * 0.5)), y0 = static_cast<int>(std::floor(y - size * 0.5));
      const int n2 = static_cast<int>(std::ceil(size));
      for (int yy = y0; yy < y0 + n2; ++yy)
        for (int xx = x0; xx < x0 + n2; ++xx) f.plot(xx, yy, static_cast<float>(z), color);
      ++st.voxels;
    }
  }
}

void drawLeaf(Frame& f, const NodeRecord& r, const std::uint8_t* bytes, const glm::dvec3& origin, double step,
              const Lighting& l, const RasterOptions& o, RasterStats& st) {
  LeafView v;
  if (!validateLeafPayload(r, bytes, rawPayloadBytes(r), &v).empty()) return;
  std::vector<glm::dvec3> sp(v.vertexCount);
  std::vector<glm::dvec3> wp(v.vertexCount);
  std::vector<char> ok(v.vertexCount);
  for (std::uint32_t i = 0; i < v.vertexCount; ++i) {
    std::uint64_t q;
    std::memcpy(&q, bytes + v.positionsOffset + std::size_t(i) * 8, 8);
    wp[i] = origin + unpackLeafPosition(q, step);
    ok[i] = f.project(wp[i], &sp[i].x, &sp[i].y, &sp[i].z);
  }
  auto attr = [&](std::size_t off, std::uint32_t i) {
    std::uint32_t x;
    std::memcpy(&x, bytes + off + std::size_t(i) * 4, 4);
    return x;
  };
  auto index = [&](std::uint32_t k) -> std::uint32_t {
    if (v.index32) {
      std::uint32_t x;
      std::memcpy(&x, bytes + v.indicesOffset + std::size_t(k) * 4, 4);
      return x;
    }
    std::uint16_t s;
    std::memcpy(&s, bytes + v.indicesOffset + std::size_t(k) * 2, 2);
    return s == kStripRestart16 ? kStripRestart32 : s;
  };
  auto tri = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    ++st.triangles;
    if (!ok[a] || !ok[b] || !ok[c]) return;
    const glm::dvec3 &A = sp[a], &B = sp[b], &C = sp[c];
    const double area = (B.x - A.x) * (C.y - A.y) - (B.y - A.y) * (C.x - A.x);
    if (area == 0.0) return;
    // Screen y points down: a counter-clockwise (front) face has negative area here.
    const bool front = area < 0.0;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({A.x, B.x, C.x}))));
    const int x1 = std::min(f.view.width - 1, static_cast<int>(std::ceil(std::max({A.x, B.x, C.x}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({A.y, B.y, C.y}))));
    const int y1 = std::min(f.view.height - 1, static_cast<int>(std::ceil(std::max({A.y, B.y, C.y}))));
    const glm::vec3 na = octDecode(attr(v.normalsOffset, a)), nb = octDecode(attr(v.normalsOffset, b)),
                    nc = octDecode(attr(v.normalsOffset, c));
    const glm::vec3 ca = unpackColor(attr(v.colorsOffset, a)), cb = unpackColor(attr(v.colorsOffset, b)),
                    cc = unpackColor(attr(v.colorsOffset, c));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        double w0 = (B.x - px) * (C.y - py) - (B.y - py) * (C.x - px);
        double w1 = (C.x - px) * (A.y - py) - (C.y - py) * (A.x - px);
        double w2 = (A.x - px) * (B.y - py) - (A.y - py) * (B.x - px);
        w0 /= area;
        w1 /= area;
        w2 /= area;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        // Perspective-correct weights.
        const double iz = w0 / A.z + w1 / B.z + w2 / C.z;
        const double p0 = w0 / A.z / iz, p1 = w1 / B.z / iz, p2 = w2 / C.z / iz;
        const glm::dvec3 wpos = p0 * wp[a] + p1 * wp[b] + p2 * wp[c];
        glm::vec3 n = glm::normalize(float(p0) * na + float(p1) * nb + float(p2) * nc);
        if (!front) n = -n;
        const glm::vec3 toEye(glm::normalize(f.view.eye - wpos));
        glm::vec3 color = shadeLambert(float(p0) * ca + float(p1) * cb + float(p2) * cc, n, toEye, l);
        if (o.classColors) color = glm::vec3(0.95f);
        f.plot(x, y, static_cast<float>(1.0 / iz), color);
      }
  };
  if (!v.strip) {
    for (std::uint32_t k = 0; k + 2 < v.indexCount; k += 3) tri(index(k), index(k + 1), index(k + 2));
  } else {
    std::uint32_t run = 0, i0 = 0, i1 = 0;
    for (std::uint32_t k = 0; k < v.indexCount; ++k) {
      const std::uint32_t x = index(k);
      if (x == kStripRestart32) {
        run = 0;
        continue;
      }
      if (run >= 2) {
        if (run % 2 == 0) tri(i0, i1, x);
        else tri(i1, i0, x);
      }
      i0 = i1;
      i1 = x;
      ++run;
    }
  }
}

}  // namespace

Image rasterizeForest(const LocalForest& forest, const View& view, const Lighting& l, const RasterOptions& o,
                      RasterStats* stats) {
  Image img(view.width, view.height, glm::vec4(l.background, 0.0f));
  std::vector<float> depth(std::size_t(view.width) * view.height, std::numeric_limits<float>::infinity());
  const double focal = view.height * 0.5 / std::tan(view.fovYDeg * 0.5 * 3.14159265358979323846 / 180.0);
  Frame f{view, view.forward(), view.right(), view.trueUp(), focal, img, depth};
  RasterStats st;
  std::vector<std::uint8_t> buf;
  for (std::uint32_t t = 0; t < forest.trees.size(); ++t) {
    const TreeIndex& ti = forest.trees[t];
    if (ti.nodes.empty()) continue;
    const glm::dvec3 origin(ti.header.origin[0], ti.header.origin[1], ti.header.origin[2]);
    std::vector<std::uint32_t> stack = {0};
    while (!stack.empty()) {
      const std::uint32_t id = stack.back();
      stack.pop_back();
      const NodeRecord& r = ti.nodes[id];
      const bool leaf = r.flags & kNodeLeaf;
      bool draw = leaf;
      if (!leaf) {
        if (o.level >= 0) {
          draw = r.level >= o.level;
        } else {
          // Projected voxel size at the nearest point of the box.
          const glm::dvec3 lo = origin + glm::dvec3(r.boundsMin[0], r.boundsMin[1], r.boundsMin[2]);
          const glm::dvec3 hi = origin + glm::dvec3(r.boundsMax[0], r.boundsMax[1], r.boundsMax[2]);
          const double dist = glm::length(glm::max(glm::max(lo - view.eye, view.eye - hi), glm::dvec3(0.0)));
          draw = dist > 0.0 && r.voxelSize * focal / dist <= o.tolerancePx;
        }
      }
      if (!draw) {
        for (std::uint32_t c : r.child)
          if (c != kNoNode) stack.push_back(c);
        continue;
      }
      if (const std::string why = readLocalPayload(forest, t, id, buf); !why.empty()) {
        if (!st.badNodes++) st.firstBad = "tree " + std::to_string(t) + " node " + std::to_string(id) + ": " + why;
        continue;
      }
      ++st.nodes;
      if (leaf) drawLeaf(f, r, buf.data(), origin, ti.header.quantStep, l, o, st);
      else drawVoxels(f, r, buf.data(), origin, l, o, st);
    }
  }
  if (stats) *stats = st;
  return img;
}

}  // namespace fv
