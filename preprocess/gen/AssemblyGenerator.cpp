// A CAD-assembly-like model: a fuselage hull with frames and stringers, and inside it
// thousands of separate, interweaving parts — routed pipes with bends, twisted wire
// bundles, brackets and plates, bolts in rows, and sliver ribbons of aspect ~1e4.
// One colour per part. Budgets are fractions of the target; slivers fill the last
// triangles so the count is exact.

#include <fv/gen/Generators.h>

#include <fv/core/Random.h>
#include <fv/format/Color.h>

#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace fv {
namespace {

// The hull of a 2M-triangle model; larger models get a larger hull (by the cube
// root of the triangle count), so parts keep their size and density, as more parts
// of a bigger machine would, rather than crowding one hull ever tighter.
constexpr double kHullLength = 200.0;
constexpr double kHullRadius = 12.0;
constexpr double kReferenceTriangles = 2e6;
constexpr double kPi = glm::pi<double>();

class Assembler {
 public:
  Assembler(MeshBuilder& out, std::uint64_t target, std::uint64_t seed)
      : mOut(out), mTarget(target), mRng(seed, 0xA55E) {
    const double scale = std::max(0.6, std::cbrt(static_cast<double>(target) / kReferenceTriangles));
    mLength = kHullLength * scale;
    mRadius = kHullRadius * scale;
  }
  double length() const { return mLength; }
  double radius() const { return mRadius; }

  std::uint64_t emitted() const { return mFaces; }
  std::uint64_t left() const { return mTarget > mFaces ? mTarget - mFaces : 0; }
  Rng& rng() { return mRng; }

  std::uint32_t color(const std::vector<glm::vec3>& palette) {
    const glm::vec3 c = palette[mRng.below(static_cast<std::uint32_t>(palette.size()))];
    const float j = mRng.uniform(0.85f, 1.1f);
    return packRgba(unitToByte(c.r * j), unitToByte(c.g * j), unitToByte(c.b * j));
  }

  // Random point inside the hull, away from the skin.
  glm::dvec3 insidePoint(double margin = 1.0) {
    const double r = (mRadius - margin) * std::sqrt(mRng.uniformD());
    const double a = mRng.uniformD(0, 2 * kPi);
    return {mRng.uniformD(0.02, 0.98) * mLength, r * std::cos(a), r * std::sin(a)};
  }
  bool inside(const glm::dvec3& p, double margin) const {
    return p.x > 0 && p.x < mLength && p.y * p.y + p.z * p.z < (mRadius - margin) * (mRadius - margin);
  }

  // Triangles a tube of `points` rings and `sides` sides takes (open ends).
  static std::uint64_t tubeTriangles(std::size_t points, int sides) { return points < 2 ? 0 : 2ull * sides * (points - 1); }

  // A tube swept along a path with parallel-transported frames; radius per point.
  void tube(const std::vector<glm::dvec3>& path, double radius, int sides, std::uint32_t rgba, double twist = 0.0) {
    if (path.size() < 2) return;
    glm::dvec3 t = glm::normalize(path[1] - path[0]);
    glm::dvec3 u = std::fabs(t.z) < 0.9 ? glm::normalize(glm::cross(t, glm::dvec3(0, 0, 1)))
                                        : glm::normalize(glm::cross(t, glm::dvec3(1, 0, 0)));
    const std::uint64_t first = mOut.vertexCount();
    for (std::size_t k = 0; k < path.size(); ++k) {
      const glm::dvec3 tn = k + 1 < path.size() ? path[k + 1] - path[k] : path[k] - path[k - 1];
      const double tl = glm::length(tn);
      if (tl > 0) {
        const glm::dvec3 nt = tn / tl;
        // Parallel transport: remove the new tangent's component, renormalize.
        u = u - glm::dot(u, nt) * nt;
        const double ul = glm::length(u);
        u = ul > 1e-12 ? u / ul : (std::fabs(nt.z) < 0.9 ? glm::normalize(glm::cross(nt, glm::dvec3(0, 0, 1)))
                                                           : glm::normalize(glm::cross(nt, glm::dvec3(1, 0, 0))));
        t = nt;
      }
      const glm::dvec3 v = glm::cross(t, u);
      for (int s = 0; s < sides; ++s) {
        const double a = 2 * kPi * s / sides + twist * static_cast<double>(k);
        const glm::dvec3 n = std::cos(a) * u + std::sin(a) * v;
        mOut.addVertex(path[k] + radius * n, glm::vec3(n), rgba);
      }
    }
    for (std::size_t k = 0; k + 1 < path.size(); ++k)
      for (int s = 0; s < sides; ++s) {
        const std::uint64_t a = first + k * sides + s, b = first + k * sides + (s + 1) % sides;
        const std::uint64_t c = a + sides, d = b + sides;
        face(a, b, d);
        face(a, d, c);
      }
  }

  // An oriented box (12 triangles, flat faces).
  void box(const glm::dvec3& c, const glm::dvec3 axis[3], const glm::dvec3& half, std::uint32_t rgba) {
    for (int f = 0; f < 6; ++f) {
      const int ax = f / 2;
      const double s = (f & 1) ? 1.0 : -1.0;
      const glm::dvec3 n = s * axis[ax];
      const glm::dvec3 a1 = axis[(ax + 1) % 3] * half[(ax + 1) % 3], a2 = axis[(ax + 2) % 3] * half[(ax + 2) % 3];
      const glm::dvec3 fc = c + n * half[ax];
      const std::uint64_t v0 = mOut.addVertex(fc - a1 - a2, glm::vec3(n), rgba);
      const std::uint64_t v1 = mOut.addVertex(fc + a1 - a2, glm::vec3(n), rgba);
      const std::uint64_t v2 = mOut.addVertex(fc + a1 + a2, glm::vec3(n), rgba);
      const std::uint64_t v3 = mOut.addVertex(fc - a1 + a2, glm::vec3(n), rgba);
      if (s > 0) {
        face(v0, v1, v2);
        face(v0, v2, v3);
      } else {
        face(v0, v2, v1);
        face(v0, v3, v2);
      }
    }
  }

  // A bolt: hexagonal head (20 triangles) and a shaft tube (16 triangles).
  void bolt(const glm::dvec3& base, const glm::dvec3& axis, double size, std::uint32_t rgba) {
    const glm::dvec3 u = std::fabs(axis.z) < 0.9 ? glm::normalize(glm::cross(axis, glm::dvec3(0, 0, 1)))
                                                 : glm::normalize(glm::cross(axis, glm::dvec3(1, 0, 0)));
    const glm::dvec3 v = glm::cross(axis, u);
    const double headH = size * 0.6;
    std::uint64_t ring[2][6];
    for (int level = 0; level < 2; ++level)
      for (int s = 0; s < 6; ++s) {
        const double a = kPi / 3 * s;
        const glm::dvec3 d = std::cos(a) * u + std::sin(a) * v;
        ring[level][s] = mOut.addVertex(base + axis * (headH * level) + d * size, glm::vec3(d), rgba);
      }
    for (int s = 0; s < 6; ++s) {
      const int n = (s + 1) % 6;
      face(ring[0][s], ring[0][n], ring[1][n]);
      face(ring[0][s], ring[1][n], ring[1][s]);
    }
    for (int level = 0; level < 2; ++level) {
      const glm::dvec3 n = level ? axis : -axis;
      std::uint64_t cap[6];
      for (int s = 0; s < 6; ++s) {
        const double a = kPi / 3 * s;
        cap[s] = mOut.addVertex(base + axis * (headH * level) + (std::cos(a) * u + std::sin(a) * v) * size,
                                glm::vec3(n), rgba);
      }
      for (int s = 1; s < 5; ++s) {
        if (level) face(cap[0], cap[s], cap[s + 1]);
        else face(cap[0], cap[s + 1], cap[s]);
      }
    }
    tube({base - axis * (size * 2.5), base}, size * 0.45, 8, rgba);
  }

  // A piece of the cylinder of radius r around the x axis: x in [x0, x1], angle in
  // [a0, a1], nx x na quads, normals outward.
  void panel(double x0, double x1, double a0, double a1, double r, int nx, int na, std::uint32_t rgba) {
    const std::uint64_t first = mOut.vertexCount();
    for (int i = 0; i <= nx; ++i)
      for (int j = 0; j <= na; ++j) {
        const double x = x0 + (x1 - x0) * i / nx, a = a0 + (a1 - a0) * j / na;
        const glm::dvec3 n(0, std::cos(a), std::sin(a));
        mOut.addVertex(glm::dvec3(x, 0, 0) + r * n, glm::vec3(n), rgba);
      }
    for (int i = 0; i < nx; ++i)
      for (int j = 0; j < na; ++j) {
        const std::uint64_t a = first + std::uint64_t(i) * (na + 1) + j, b = a + 1;
        const std::uint64_t c = a + (na + 1), d = c + 1;
        face(a, d, c);
        face(a, b, d);
      }
  }

  // A flat strip along a line: two triangles of aspect length / width.
  void ribbon(const glm::dvec3& a, const glm::dvec3& b, double width, const glm::dvec3& side, std::uint32_t rgba) {
    const glm::dvec3 n = glm::normalize(glm::cross(b - a, side));
    const glm::dvec3 w = side * (width * 0.5);
    const std::uint64_t v0 = mOut.addVertex(a - w, glm::vec3(n), rgba), v1 = mOut.addVertex(b - w, glm::vec3(n), rgba);
    const std::uint64_t v2 = mOut.addVertex(b + w, glm::vec3(n), rgba), v3 = mOut.addVertex(a + w, glm::vec3(n), rgba);
    face(v0, v1, v2);
    face(v0, v2, v3);
  }
  // One needle triangle (the last odd triangle of the budget).
  void needle(const glm::dvec3& a, const glm::dvec3& b, double width, const glm::dvec3& side, std::uint32_t rgba) {
    const glm::dvec3 n = glm::normalize(glm::cross(b - a, side));
    const std::uint64_t v0 = mOut.addVertex(a, glm::vec3(n), rgba), v1 = mOut.addVertex(b, glm::vec3(n), rgba);
    const std::uint64_t v2 = mOut.addVertex(0.5 * (a + b) + side * width, glm::vec3(n), rgba);
    face(v0, v1, v2);
  }

 private:
  void face(std::uint64_t a, std::uint64_t b, std::uint64_t c) {
    mOut.addFace(a, b, c);
    ++mFaces;
  }

  MeshBuilder& mOut;
  std::uint64_t mTarget;
  std::uint64_t mFaces = 0;
  Rng mRng;
  double mLength = kHullLength, mRadius = kHullRadius;
};

glm::dvec3 randomUnit(Rng& r) {
  const double z = r.uniformD(-1, 1), a = r.uniformD(0, 2 * kPi), s = std::sqrt(1 - z * z);
  return {s * std::cos(a), s * std::sin(a), z};
}

// Hull skin, circular frames and longitudinal stringers.
void buildHull(Assembler& as, std::uint64_t budget) {
  const std::vector<glm::vec3> skin = {{0.78f, 0.80f, 0.78f}}, frame = {{0.55f, 0.62f, 0.50f}, {0.60f, 0.60f, 0.62f}};
  const int sides = std::clamp(static_cast<int>(std::sqrt(budget * 0.6 / 2.0)), 16, 512);
  // Skin: curved panels between frames, one part each, with a cutaway over the
  // front top so the interior shows from outside (and hides from everywhere else).
  const std::uint64_t skinBudget = budget * 6 / 10;
  // Bays and sectors grow with the budget, so a small model keeps a small hull.
  const int bays = std::clamp(static_cast<int>(budget / 3000), 2, 16), sectors = std::clamp(static_cast<int>(budget / 4000), 4, 12);
  const int cells = std::max(1, static_cast<int>(std::sqrt(double(skinBudget) / (2.0 * bays * sectors))));
  const std::uint32_t skinColor = as.color(skin);
  for (int b = 0; b < bays; ++b)
    for (int sc = 0; sc < sectors; ++sc) {
      const double x0 = as.length() * b / bays, x1 = as.length() * (b + 1) / bays;
      const double a0 = 2 * kPi * sc / sectors, a1 = 2 * kPi * (sc + 1) / sectors;
      const double mid = 0.5 * (a0 + a1);
      if (b < bays * 45 / 100 && mid > kPi * 0.25 && mid < kPi * 0.8) continue;  // the cutaway
      as.panel(x0, x1, a0, a1, as.radius(), cells, cells, skinColor);
    }
  // Frames: rings of rectangular-ish section (tubes with 4 sides).
  const std::uint64_t frameBudget = budget * 35 / 100;
  const int frameSegments = std::clamp(sides / 2, 12, 128);
  const int frames = std::max(1, static_cast<int>(frameBudget / Assembler::tubeTriangles(frameSegments + 1, 4)));
  for (int f = 0; f < frames; ++f) {
    const double x = as.length() * (f + 0.5) / frames;
    std::vector<glm::dvec3> ring;
    for (int s = 0; s <= frameSegments; ++s) {
      const double a = 2 * kPi * s / frameSegments;
      ring.push_back({x, (as.radius() - 0.35) * std::cos(a), (as.radius() - 0.35) * std::sin(a)});
    }
    as.tube(ring, 0.3, 4, as.color(frame));
  }
  // Stringers: thin boxes along the skin, one per bay.
  const int stringers = std::clamp(static_cast<int>(budget * 15 / 100 / (12 * bays)), 1, 48);
  for (int s = 0; s < stringers; ++s) {
    const double a = 2 * kPi * (s + 0.5) / stringers;
    if (a > kPi * 0.25 && a < kPi * 0.8) continue;  // none across the cutaway
    const glm::dvec3 radial(0, std::cos(a), std::sin(a));
    const glm::dvec3 ax[3] = {{1, 0, 0}, radial, glm::cross(glm::dvec3(1, 0, 0), radial)};
    const std::uint32_t c = as.color(frame);
    for (int b = 0; b < bays; ++b)
      as.box(glm::dvec3(as.length() * (b + 0.5) / bays, 0, 0) + radial * (as.radius() - 0.2), ax,
             {as.length() * 0.5 / bays, 0.15, 0.05}, c);
  }
  // The cabin floor, the biggest occluder inside: a grid of panels.
  const glm::dvec3 ax[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const std::uint32_t floorColor = as.color({{0.45f, 0.42f, 0.38f}});
  const int panelsX = std::clamp(static_cast<int>(budget / 2500), 1, 32), panelsY = std::clamp(panelsX / 5, 1, 6);
  const double px = as.length() * 0.98 / panelsX, py = as.radius() * 1.8 / panelsY;
  for (int i = 0; i < panelsX; ++i)
    for (int j = 0; j < panelsY; ++j)
      as.box({as.length() * 0.01 + px * (i + 0.5), -as.radius() * 0.9 + py * (j + 0.5), -as.radius() * 0.35}, ax,
             {px * 0.5, py * 0.5, 0.08}, floorColor);
}

// Pipes routed mostly along the fuselage, with rounded 90-degree bends.
void buildPipes(Assembler& as, std::uint64_t budget) {
  const std::vector<glm::vec3> palette = {{0.75f, 0.75f, 0.78f}, {0.20f, 0.55f, 0.25f}, {0.85f, 0.75f, 0.15f},
                                          {0.20f, 0.35f, 0.75f}, {0.80f, 0.40f, 0.10f}};
  Rng& r = as.rng();
  const std::uint64_t stop = as.emitted() + budget;
  while (as.emitted() < stop) {
    const double radius = r.uniformD(0.08, 0.6);
    const int sides = radius > 0.3 ? 16 : (radius > 0.15 ? 12 : 8);
    std::vector<glm::dvec3> corners = {as.insidePoint(1.5)};
    int lastAxis = -1;  // axis of the last segment laid: never run back along it
    int axis = 0;
    double sign = r.uniform() < 0.5 ? 1 : -1;
    const int turns = 2 + static_cast<int>(r.below(6));
    for (int t = 0; t < turns; ++t) {
      for (int tries = 0; tries < 8; ++tries) {
        glm::dvec3 dir(0.0);
        dir[axis] = sign;
        const double len = r.uniformD(4.0, axis == 0 ? 45.0 : 10.0);
        const glm::dvec3 next = corners.back() + dir * len;
        if (as.inside(next, 1.0)) {
          corners.push_back(next);
          lastAxis = axis;
          break;
        }
        sign = -sign;
      }
      // Turn to a perpendicular axis, mostly staying along x.
      const int from = lastAxis < 0 ? axis : lastAxis;
      axis = from != 0 ? 0 : 1 + static_cast<int>(r.below(2));
      sign = r.uniform() < 0.5 ? 1 : -1;
    }
    if (corners.size() < 2) continue;
    // Round every corner with an arc of bend radius 3r.
    std::vector<glm::dvec3> path = {corners[0]};
    for (std::size_t k = 1; k + 1 < corners.size(); ++k) {
      const glm::dvec3 din = glm::normalize(corners[k] - corners[k - 1]);
      const glm::dvec3 dout = glm::normalize(corners[k + 1] - corners[k]);
      const double bend = std::min({radius * 3.0, glm::length(corners[k] - corners[k - 1]) * 0.45,
                                    glm::length(corners[k + 1] - corners[k]) * 0.45});
      const glm::dvec3 a = corners[k] - din * bend, b = corners[k] + dout * bend;
      for (int s = 0; s <= 6; ++s) {
        const double t = s / 6.0;
        path.push_back((1 - t) * (1 - t) * a + 2 * t * (1 - t) * corners[k] + t * t * b);
      }
    }
    path.push_back(corners.back());
    // Straight runs get a ring every two units, as a CAD tessellator's chord limit
    // would: long pipes then cross node boundaries with short triangles.
    std::vector<glm::dvec3> fine = {path[0]};
    for (std::size_t k = 1; k < path.size(); ++k) {
      const int pieces = std::max(1, static_cast<int>(glm::length(path[k] - path[k - 1]) / 2.0));
      for (int s = 1; s <= pieces; ++s) fine.push_back(path[k - 1] + (path[k] - path[k - 1]) * (double(s) / pieces));
    }
    if (as.emitted() + Assembler::tubeTriangles(fine.size(), sides) > stop) break;
    as.tube(fine, radius, sides, as.color(palette));
  }
}

// Bundles of thin wires twisting around a smooth random curve: they interweave with
// each other and with the pipes.
void buildWires(Assembler& as, std::uint64_t budget) {
  const std::vector<glm::vec3> palette = {{0.85f, 0.10f, 0.10f}, {0.92f, 0.92f, 0.90f}, {0.12f, 0.12f, 0.12f},
                                          {0.95f, 0.55f, 0.05f}, {0.15f, 0.30f, 0.90f}, {0.10f, 0.65f, 0.20f}};
  Rng& r = as.rng();
  const std::uint64_t stop = as.emitted() + budget;
  while (as.emitted() < stop) {
    // Catmull-Rom spline through a few control points.
    std::vector<glm::dvec3> ctrl = {as.insidePoint(1.2)};
    const int n = 4 + static_cast<int>(r.below(5));
    for (int k = 1; k < n; ++k) {
      glm::dvec3 p = ctrl.back() + glm::dvec3(r.uniformD(-25, 25), r.uniformD(-4, 4), r.uniformD(-4, 4));
      for (int tries = 0; tries < 6 && !as.inside(p, 1.2); ++tries)
        p = ctrl.back() + glm::dvec3(r.uniformD(-25, 25), r.uniformD(-4, 4), r.uniformD(-4, 4));
      if (as.inside(p, 1.2)) ctrl.push_back(p);
    }
    if (ctrl.size() < 2) continue;
    std::vector<glm::dvec3> axis;
    for (std::size_t k = 0; k + 1 < ctrl.size(); ++k) {
      const glm::dvec3 p0 = ctrl[k ? k - 1 : 0], p1 = ctrl[k], p2 = ctrl[k + 1], p3 = ctrl[std::min(k + 2, ctrl.size() - 1)];
      const int steps = std::max(4, static_cast<int>(glm::length(p2 - p1) / 0.5));
      for (int s = 0; s < steps; ++s) {
        const double t = double(s) / steps, t2 = t * t, t3 = t2 * t;
        axis.push_back(0.5 * ((2.0 * p1) + (-p0 + p2) * t + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2 +
                              (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * t3));
      }
    }
    axis.push_back(ctrl.back());
    const int wires = 3 + static_cast<int>(r.below(10));
    const double bundle = 0.05 + 0.03 * wires;
    const double wireR = r.uniformD(0.025, 0.07);
    const double twist = r.uniformD(0.05, 0.3);
    const std::uint64_t per = Assembler::tubeTriangles(axis.size(), 6);
    for (int w = 0; w < wires; ++w) {
      if (as.emitted() + per > stop) return;
      // Helix around the bundle axis.
      std::vector<glm::dvec3> path;
      glm::dvec3 u(0, 1, 0);
      for (std::size_t k = 0; k < axis.size(); ++k) {
        const glm::dvec3 t = glm::normalize(k + 1 < axis.size() ? axis[k + 1] - axis[k] : axis[k] - axis[k - 1]);
        u = glm::normalize(u - glm::dot(u, t) * t + glm::dvec3(1e-9, 0, 0));
        const glm::dvec3 v = glm::cross(t, u);
        const double a = 2 * kPi * w / wires + twist * static_cast<double>(k);
        const double rr = bundle * (0.6 + 0.4 * ((w * 7) % 5) / 4.0);
        path.push_back(axis[k] + rr * (std::cos(a) * u + std::sin(a) * v));
      }
      as.tube(path, wireR, 6, as.color(palette));
    }
  }
}

// Brackets and plates with rows of bolts on them.
void buildBracketsAndBolts(Assembler& as, std::uint64_t plateBudget, std::uint64_t boltBudget) {
  const std::vector<glm::vec3> plates = {{0.45f, 0.62f, 0.45f}, {0.62f, 0.62f, 0.65f}, {0.30f, 0.45f, 0.60f}};
  const std::vector<glm::vec3> bolts = {{0.70f, 0.70f, 0.72f}, {0.80f, 0.65f, 0.25f}, {0.35f, 0.35f, 0.38f}};
  Rng& r = as.rng();
  const std::uint64_t stop = as.emitted() + plateBudget + boltBudget;
  const double boltsPerPlate = std::max(1.0, static_cast<double>(boltBudget) / 56.0 /
                                                 std::max(1.0, static_cast<double>(plateBudget) / 12.0));
  while (as.emitted() + 12 <= stop) {
    glm::dvec3 ax[3];
    // Mostly aligned with the fuselage, sometimes tilted.
    if (r.uniform() < 0.7) {
      const int p = static_cast<int>(r.below(3));
      ax[0] = glm::dvec3(0);
      ax[0][p] = 1;
      ax[1] = glm::dvec3(0);
      ax[1][(p + 1) % 3] = 1;
    } else {
      ax[0] = randomUnit(r);
      ax[1] = glm::normalize(glm::cross(ax[0], randomUnit(r)));
    }
    ax[2] = glm::cross(ax[0], ax[1]);
    const glm::dvec3 half(r.uniformD(0.3, 3.0), r.uniformD(0.3, 2.0), r.uniformD(0.02, 0.15));
    const glm::dvec3 c = as.insidePoint(2.0);
    as.box(c, ax, half, as.color(plates));
    const std::uint32_t boltColor = as.color(bolts);
    const double size = std::min(half.x, half.y) * r.uniformD(0.05, 0.12);
    int count = static_cast<int>(boltsPerPlate * r.uniformD(0.5, 1.5));
    for (int b = 0; b < count && as.emitted() + 56 <= stop; ++b) {
      const double t = count > 1 ? double(b) / (count - 1) : 0.5;
      const glm::dvec3 at = c + ax[0] * (half.x * 0.85 * (2 * t - 1)) + ax[1] * (half.y * 0.7 * ((b % 2) ? 1 : -1)) +
                            ax[2] * half.z;
      as.bolt(at, ax[2], size, boltColor);
    }
  }
}

// Sliver ribbons: 2 triangles of aspect ~1e4 each; the last odd triangle is a needle.
void buildSlivers(Assembler& as) {
  const std::vector<glm::vec3> palette = {{0.95f, 0.95f, 0.85f}, {0.90f, 0.80f, 0.20f}, {0.60f, 0.60f, 0.60f}};
  Rng& r = as.rng();
  while (as.left() > 0) {
    const glm::dvec3 a = as.insidePoint(1.0);
    const glm::dvec3 dir = glm::normalize(glm::dvec3(r.uniformD(-1, 1) * 3, r.uniformD(-1, 1), r.uniformD(-1, 1)));
    double len = r.uniformD(5.0, 25.0);
    glm::dvec3 b = a + dir * len;
    for (int tries = 0; tries < 6 && !as.inside(b, 0.5); ++tries) {
      len *= 0.7;
      b = a + ((tries & 1) ? dir : -dir) * len;
    }
    if (!as.inside(b, 0.5)) continue;
    const glm::dvec3 side = glm::normalize(glm::cross(dir, randomUnit(r)));
    const double width = len * r.uniformD(0.6e-4, 1.5e-4);
    if (as.left() >= 2) as.ribbon(a, b, width, side, as.color(palette));
    else as.needle(a, b, width, side, as.color(palette));
  }
}

}  // namespace

void generateAssembly(const GenOptions& options, MeshBuilder& out) {
  const std::uint64_t n = options.triangles;
  Assembler as(out, n, options.seed);
  if (n < 200) {  // too few for parts: slivers only
    buildSlivers(as);
    return;
  }
  buildHull(as, n * 8 / 100);
  buildPipes(as, std::min(as.left(), n * 30 / 100));
  buildWires(as, std::min(as.left(), n * 27 / 100));
  buildBracketsAndBolts(as, std::min(as.left(), n * 8 / 100), std::min(as.left(), n * 20 / 100));
  buildSlivers(as);
}

}  // namespace fv
