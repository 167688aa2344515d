#include "OrbitController.h"

#include <algorithm>
#include <cmath>

namespace fv {

bool OrbitController::rowShaped(const glm::dvec3& lo, const glm::dvec3& hi) { return (hi.x - lo.x) > 2.0 * (hi.y - lo.y); }

View OrbitController::homeView(const glm::dvec3& lo, const glm::dvec3& hi, int width, int height) {
  double azimuth = 0.0, elevation = 0.0;
  framingAngles(lo, hi, &azimuth, &elevation);
  return rowShaped(lo, hi) ? fittedView(lo, hi, azimuth, elevation, width, height)
                           : framingView(lo, hi, azimuth, elevation, width, height);
}

void OrbitController::home(const glm::dvec3& lo, const glm::dvec3& hi, int width, int height) {
  framingAngles(lo, hi, &azimuthDeg, &elevationDeg);
  const View v = homeView(lo, hi, std::max(1, width), std::max(1, height));
  target = v.target;
  distance = safeLength(v.eye - v.target);
  fovYDeg = v.fovYDeg;
}

void OrbitController::framingAngles(const glm::dvec3& lo, const glm::dvec3& hi, double* azimuthDeg, double* elevationDeg) {
  const bool row = rowShaped(lo, hi);
  *azimuthDeg = row ? -80.0 : 35.0;
  *elevationDeg = row ? 15.0 : 25.0;
}

void OrbitController::orbit(double dx, double dy) {
  azimuthDeg -= dx * 0.3;
  elevationDeg = std::clamp(elevationDeg + dy * 0.3, -89.0, 89.0);
}

void OrbitController::pan(double dx, double dy, int height) {
  const View v = view(std::max(1, height), std::max(1, height));
  const double perPixel = v.pixelSizeAt(distance);  // world units per pixel at the target
  target += (-dx * v.right() + dy * v.trueUp()) * perPixel;
}

void OrbitController::dolly(double steps) { distance = std::max(1e-9, distance * std::pow(0.85, steps)); }

View OrbitController::view(int width, int height) const {
  const double k = 3.14159265358979323846 / 180.0, a = azimuthDeg * k, e = elevationDeg * k;
  View v;
  v.width = width;
  v.height = height;
  v.fovYDeg = fovYDeg;
  v.target = target;
  v.eye = target + distance * glm::dvec3(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
  v.up = {0.0, 0.0, 1.0};
  return v;
}

}  // namespace fv
