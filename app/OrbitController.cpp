#include "OrbitController.h"

#include <algorithm>
#include <cmath>

namespace fv {

void OrbitController::frame(const glm::dvec3& lo, const glm::dvec3& hi) {
  const View v = framingView(lo, hi, azimuthDeg, elevationDeg, 4, 3, fovYDeg);
  target = v.target;
  distance = glm::length(v.eye - v.target);
}

void OrbitController::framingAngles(const glm::dvec3& lo, const glm::dvec3& hi, double* azimuthDeg, double* elevationDeg) {
  const bool row = (hi.x - lo.x) > 2.0 * (hi.y - lo.y);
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
