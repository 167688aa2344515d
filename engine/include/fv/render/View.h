#pragma once
// A pinhole view: double-precision eye and target (the world may sit at 1e7), the
// vertical field of view and the image size. Everything that renders — the GL
// renderer, the Embree reference, the bench — takes one.

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace fv {

// The largest coordinate's magnitude.
inline double maxAbs(const glm::dvec3& v) { return std::max({std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)}); }

// Positions (eyes, targets, instances) beyond this are refused: squared distances,
// the refiner's and the projection's, overflow past ~1e154.
constexpr double kFarthestCoordinate = 1e100;
// A model further from the origin than this many times its own size has under 1/8
// of a double's 53 bits left for its detail (at 1e16 a 100-unit model moves in steps
// of 2): fv-build builds no such forest and the renderer places no instance there.
constexpr double kMostTimesItsSize = 1e15;

// "it lies R times its own size from the origin, ... (at most 1e+15 times)", where R
// just past the bound would print as the bound itself: "over 1e+15" then.
inline std::string timesItsSize(double ratio) {
  char r[32], bound[32];
  std::snprintf(r, sizeof r, "%.3g", ratio);
  std::snprintf(bound, sizeof bound, "%.3g", kMostTimesItsSize);
  return std::string(ratio > kMostTimesItsSize && std::string(r) == bound ? "over " : "") + r + " times";
}

// The length of v without overflow or underflow in its squares (1e155 or 1e-300).
inline double safeLength(const glm::dvec3& v) {
  const double m = maxAbs(v);
  return m > 0.0 && std::isfinite(m) ? m * glm::length(v / m) : m;
}
inline glm::dvec3 safeNormalize(const glm::dvec3& v) { return v / safeLength(v); }

// Half the box's diagonal; for a box of no size (one point), a billionth of its
// distance from the origin, or of a unit. Relative, not a fixed floor: a fixed 1e-9
// made a model of 1e-12 a speck, and a near plane of 1e-9 clipped it away.
inline double boxRadius(const glm::dvec3& lo, const glm::dvec3& hi) {
  const double half = 0.5 * safeLength(hi - lo);
  return half > 0.0 ? half : 1e-9 * std::max(1.0, safeLength(0.5 * (lo + hi)));
}

// Why an eye, a target and an up give no camera frame ("" when they give one): the
// eye on the target, or up along the line of sight (the frame's right is then
// cross(forward, up) = 0, and every ray and matrix NaN: a blank frame or an Embree
// assertion).
inline std::string cameraFrameProblem(const glm::dvec3& eye, const glm::dvec3& target, const glm::dvec3& up) {
  for (const glm::dvec3& v : {eye, target, up})
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) return "eye, target and up must be finite";
  const glm::dvec3 d = target - eye;
  const double ld = safeLength(d), lu = safeLength(up);
  if (!std::isfinite(ld)) return "eye and target are too far apart for double precision";
  if (!(ld > 0.0)) return "eye and target coincide";
  if (!(lu > 0.0)) return "up is zero";
  if (!(glm::length(glm::cross(d / ld, up / lu)) > 1e-6)) return "up is along the line of sight";
  return {};
}

struct View {
  glm::dvec3 eye{0.0, -10.0, 0.0};
  glm::dvec3 target{0.0};
  glm::dvec3 up{0.0, 0.0, 1.0};
  double fovYDeg = 50.0;
  int width = 1024;
  int height = 768;
  double zNear = 0.0;  // 0: chosen from the scene

  // "" when the view can be rendered (cameraFrameProblem, and a field of view in (0, 180) degrees).
  std::string problem() const {
    if (!(fovYDeg > 0.0 && fovYDeg < 180.0)) return "the field of view must be between 0 and 180 degrees";
    return cameraFrameProblem(eye, target, up);
  }
  double aspect() const { return static_cast<double>(width) / static_cast<double>(height); }
  // Orthonormal camera frame: forward, right, true up.
  glm::dvec3 forward() const { return safeNormalize(target - eye); }
  glm::dvec3 right() const { return safeNormalize(glm::cross(forward(), safeNormalize(up))); }
  glm::dvec3 trueUp() const { return glm::cross(right(), forward()); }
  // glm::lookAt(eye, target, up) from the frame above: glm's normalizes the squares
  // as they are, and an eye 1e-300 from its target (a valid view) came out NaN, a
  // blank frame. `withEye` false: the rotation alone (for eye-relative drawing).
  glm::dmat4 viewMatrix(bool withEye = true) const {
    const glm::dvec3 f = forward(), s = right(), u = trueUp();
    glm::dmat4 m(1.0);
    for (int i = 0; i < 3; ++i) m[i][0] = s[i], m[i][1] = u[i], m[i][2] = -f[i];
    if (withEye) m[3][0] = -glm::dot(s, eye), m[3][1] = -glm::dot(u, eye), m[3][2] = glm::dot(f, eye);
    return m;
  }
  // World-space size of one pixel at distance d along the view axis.
  double pixelSizeAt(double d) const { return 2.0 * d * std::tan(fovYDeg * 0.5 * 3.14159265358979323846 / 180.0) / height; }
  // Direction through the image point (px, py), pixels from the top-left corner.
  glm::dvec3 rayDirection(double px, double py) const {
    const double t = std::tan(fovYDeg * 0.5 * 3.14159265358979323846 / 180.0);
    const double x = (2.0 * px / width - 1.0) * t * aspect();
    const double y = (1.0 - 2.0 * py / height) * t;
    return glm::normalize(forward() + x * right() + y * trueUp());
  }
};

}  // namespace fv

namespace fv {

// A view of the box [lo, hi] from the given azimuth (around +z, from +x) and
// elevation, far enough for the bounding sphere to fill the field of view.
inline View framingView(const glm::dvec3& lo, const glm::dvec3& hi, double azimuthDeg, double elevationDeg,
                        int width, int height, double fovYDeg = 50.0, double distanceScale = 1.0) {
  const double kDeg = 3.14159265358979323846 / 180.0;
  View v;
  v.width = width;
  v.height = height;
  v.fovYDeg = fovYDeg;
  v.target = 0.5 * (lo + hi);
  const double radius = boxRadius(lo, hi);
  const double fov = std::fmin(fovYDeg, fovYDeg * v.aspect()) * kDeg;
  const double dist = distanceScale * radius / std::sin(fov * 0.5);
  const double a = azimuthDeg * kDeg, e = elevationDeg * kDeg;
  v.eye = v.target + dist * glm::dvec3(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
  v.up = {0.0, 0.0, 1.0};
  return v;
}

// framingView's, as near as keeps the box's eight corners within `margin` of the
// field of view: a long box (forests stood in a row) fills the width, where the
// sphere round it fills only the height. Never farther than framingView.
inline View fittedView(const glm::dvec3& lo, const glm::dvec3& hi, double azimuthDeg, double elevationDeg, int width,
                       int height, double fovYDeg = 50.0, double margin = 0.9) {
  View v = framingView(lo, hi, azimuthDeg, elevationDeg, width, height, fovYDeg);
  const glm::dvec3 f = v.forward(), r = v.right(), u = v.trueUp();
  const double tanV = std::tan(fovYDeg * 0.5 * 3.14159265358979323846 / 180.0) * margin, tanH = tanV * v.aspect();
  const double radius = boxRadius(lo, hi);
  double dist = 0.0;
  for (int k = 0; k < 8; ++k) {
    const glm::dvec3 c((k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z);
    const glm::dvec3 off = c - v.target;
    const double toEye = -glm::dot(off, f);  // how far the corner lies toward the eye
    dist = std::max({dist, toEye + std::fabs(glm::dot(off, r)) / tanH, toEye + std::fabs(glm::dot(off, u)) / tanV,
                     toEye + 0.1 * radius});
  }
  const double sphere = safeLength(v.eye - v.target);
  if (dist > 0.0 && dist < sphere) v.eye = v.target - f * dist;
  return v;
}

}  // namespace fv
