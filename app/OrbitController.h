#pragma once
// Mouse navigation of the interactive window: drag to orbit, right-drag (or
// shift-drag) to pan, wheel to dolly toward the target; double precision so a model
// at 1e7 navigates as one at the origin.

#include <fv/render/View.h>

namespace fv {

struct OrbitController {
  glm::dvec3 target{0.0};
  double distance = 10.0;
  double azimuthDeg = 35.0, elevationDeg = 25.0;
  double fovYDeg = 50.0;

  void frame(const glm::dvec3& lo, const glm::dvec3& hi);
  void orbit(double dxPixels, double dyPixels);
  void pan(double dxPixels, double dyPixels, int viewportHeight);
  void dolly(double steps);
  View view(int width, int height) const;
};

}  // namespace fv
