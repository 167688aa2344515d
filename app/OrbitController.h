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

  // A scene much wider in x than in y: forests stood in a row (--row).
  static bool rowShaped(const glm::dvec3& lo, const glm::dvec3& hi);
  // The framing view's angles for a scene of bounds [lo, hi]: 35 degrees around, 25
  // up; a row from the front, where 35 degrees would line its forests up one behind
  // the other.
  static void framingAngles(const glm::dvec3& lo, const glm::dvec3& hi, double* azimuthDeg, double* elevationDeg);
  // The Home view of a width x height window: framingView at framingAngles (the
  // bounding sphere fills the height: the benchmarks' framing distance), a row
  // nearer, its box fitted to the width (fittedView).
  static View homeView(const glm::dvec3& lo, const glm::dvec3& hi, int width, int height);
  void home(const glm::dvec3& lo, const glm::dvec3& hi, int width, int height);
  void orbit(double dxPixels, double dyPixels);
  void pan(double dxPixels, double dyPixels, int viewportHeight);
  void dolly(double steps);
  View view(int width, int height) const;
};

}  // namespace fv
