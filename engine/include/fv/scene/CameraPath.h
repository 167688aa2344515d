#pragma once
// Camera paths for inspection sessions and benchmarks (JSON):
//   {"fov_y_deg": 50, "keyframes": [{"t": 0.0, "eye": [x, y, z], "target": [x, y, z],
//                                    "up": [0, 0, 1]}, ...]}
// Eye and target follow uniform Catmull-Rom splines through the keyframes (times
// strictly increasing); up is interpolated linearly. With "space": "bounds", eye and
// target are fractions of the scene's bounding box (0..1 per axis, outside allowed),
// so one path file serves a model class at any size; resolve() maps them.

#include <fv/render/View.h>

#include <filesystem>
#include <string>
#include <vector>

namespace fv {

struct CameraKey {
  double t = 0.0;
  glm::dvec3 eye{0.0}, target{0.0}, up{0.0, 0.0, 1.0};
};

class CameraPath {
 public:
  double fovYDeg = 50.0;
  bool boundsSpace = false;  // keys are fractions of the scene bounds until resolve()
  std::vector<CameraKey> keys;

  // Maps bounds-space keys into the world box [lo, hi]; a world-space path is
  // unchanged. Throws fv::Error when a keyframe's eye lands on its target there.
  CameraPath resolve(const glm::dvec3& lo, const glm::dvec3& hi) const;

  double duration() const { return keys.empty() ? 0.0 : keys.back().t - keys.front().t; }
  // The view at time t (clamped to the path), with the given image size.
  View at(double t, int width, int height) const;

  // Throws fv::Error naming the file and the problem.
  static CameraPath load(const std::filesystem::path& file);
  // load(), then resolve() into [lo, hi]; its errors name the file too.
  static CameraPath load(const std::filesystem::path& file, const glm::dvec3& lo, const glm::dvec3& hi);
  static CameraPath parse(const std::string& json, const std::string& name);
  std::string toJson() const;
  // A 10-second overview orbit around the box (one lap, elevation swinging 15-35
  // degrees), far enough for the bounding sphere to fill the view times distanceScale.
  static CameraPath orbit(const glm::dvec3& lo, const glm::dvec3& hi, double seconds = 10.0, double fovYDeg = 50.0,
                          double distanceScale = 1.0);
};

}  // namespace fv
