#include <fv/scene/CameraPath.h>

#include "JsonInput.h"

#include <fv/core/Error.h>
#include <fv/core/ReadFile.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace fv {
namespace {

glm::dvec3 catmullRom(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, const glm::dvec3& p3, double t) {
  const double t2 = t * t, t3 = t2 * t;
  return 0.5 * ((2.0 * p1) + (-p0 + p2) * t + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2 +
                (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * t3);
}

glm::dvec3 vec(const nlohmann::json& j, const char* key) {
  if (!j.contains(key)) throw Error(std::string("needs '") + key + "'");
  const auto& a = j.at(key);
  if (!a.is_array() || a.size() != 3 || !a[0].is_number() || !a[1].is_number() || !a[2].is_number())
    throw Error(std::string("'") + key + "' must be [x, y, z]");
  glm::dvec3 v(a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
  if (!std::isfinite(v.x + v.y + v.z)) throw Error(std::string("'") + key + "' is not finite");
  if (maxAbs(v) > kFarthestCoordinate) throw Error(std::string("'") + key + "' is beyond 1e100 from the origin");
  return v;
}

}  // namespace

View CameraPath::at(double t, int width, int height) const {
  View v;
  v.width = width;
  v.height = height;
  v.fovYDeg = fovYDeg;
  if (keys.empty()) return v;
  if (keys.size() == 1 || t <= keys.front().t) {
    v.eye = keys.front().eye;
    v.target = keys.front().target;
    v.up = safeNormalize(keys.front().up);
    return v;
  }
  if (t >= keys.back().t) {
    v.eye = keys.back().eye;
    v.target = keys.back().target;
    v.up = safeNormalize(keys.back().up);
    return v;
  }
  std::size_t i = 0;
  while (i + 2 < keys.size() && keys[i + 1].t <= t) ++i;
  const CameraKey& a = keys[i];
  const CameraKey& b = keys[i + 1];
  const CameraKey& a0 = keys[i > 0 ? i - 1 : i];
  const CameraKey& b1 = keys[std::min(i + 2, keys.size() - 1)];
  const double u = (t - a.t) / (b.t - a.t);
  v.eye = catmullRom(a0.eye, a.eye, b.eye, b1.eye, u);
  v.target = catmullRom(a0.target, a.target, b.target, b1.target, u);
  // Keyframes each look somewhere, but the splines between them may cross (an eye
  // flying through its target): there the line of sight is the keyframes' blended,
  // at their blended distance, or the nearer keyframe's where the two are opposed.
  const glm::dvec3 da = a.target - a.eye, db = b.target - b.eye;
  const double reach = std::max(safeLength(da), safeLength(db));
  if (reach > 0.0 && !(safeLength(v.target - v.eye) > 1e-6 * reach)) {
    glm::dvec3 dir = glm::mix(safeNormalize(da), safeNormalize(db), u);
    if (!(safeLength(dir) > 1e-3)) dir = safeNormalize(u < 0.5 ? da : db);
    v.target = v.eye + safeNormalize(dir) * glm::mix(safeLength(da), safeLength(db), u);
  }
  // Keyframes' ups each make a frame with their own line of sight, but their blend
  // may be zero (up turned over) or lie along the blended line of sight: then the
  // nearer keyframe's up, or the farther's, or any normal to the line of sight.
  v.up = glm::mix(a.up, b.up, u);
  for (const glm::dvec3& up : {u < 0.5 ? a.up : b.up, u < 0.5 ? b.up : a.up}) {
    if (cameraFrameProblem(v.eye, v.target, v.up).empty()) break;
    v.up = up;
  }
  if (!cameraFrameProblem(v.eye, v.target, v.up).empty() && safeLength(v.target - v.eye) > 0.0) {
    const glm::dvec3 f = safeNormalize(v.target - v.eye);
    v.up = std::fabs(f.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
  }
  v.up = safeNormalize(v.up);
  return v;
}

CameraPath CameraPath::parse(const std::string& text, const std::string& name) {
  const nlohmann::json j = parseJsonInput(text, name);
  try {
    CameraPath p;
    if (!j.is_object()) throw Error("must be a JSON object");
    // Every field is one of these: toJson writes no other.
    checkFields(j, {"fov_y_deg", "space", "keyframes"});
    if (j.contains("fov_y_deg") && !j["fov_y_deg"].is_number()) throw Error("fov_y_deg must be a number");
    p.fovYDeg = j.value("fov_y_deg", 50.0);
    const nlohmann::json space = j.value("space", nlohmann::json("world"));
    if (space != "world" && space != "bounds") throw Error("space must be \"world\" or \"bounds\"");
    p.boundsSpace = space == "bounds";
    if (!(p.fovYDeg > 0.5 && p.fovYDeg < 179.0)) throw Error("fov_y_deg must be over 0.5 and under 179 (degrees)");
    if (!j.contains("keyframes") || !j["keyframes"].is_array() || j["keyframes"].empty())
      throw Error("needs a non-empty \"keyframes\" array");
    for (const auto& k : j["keyframes"]) {
      CameraKey c;
      const std::string where = "keyframe " + std::to_string(p.keys.size());
      try {
        if (!k.is_object() || !k.contains("t") || !k["t"].is_number()) throw Error("needs a number \"t\"");
        checkFields(k, {"t", "eye", "target", "up"});
        c.t = k["t"].get<double>();
        c.eye = vec(k, "eye");
        c.target = vec(k, "target");
        c.up = k.contains("up") ? vec(k, "up") : glm::dvec3(0, 0, 1);
      } catch (const std::exception& e) {
        throw Error(where + ": " + e.what());
      }
      const std::string bad = cameraFrameProblem(c.eye, c.target, c.up);
      if (!bad.empty()) throw Error(where + ": " + bad);
      if (!std::isfinite(c.t)) throw Error(where + ": t is not finite");
      if (!p.keys.empty() && !(c.t > p.keys.back().t))
        throw Error(where + ": t must be later than keyframe " + std::to_string(p.keys.size() - 1) + "'s (times must increase)");
      p.keys.push_back(c);
    }
    return p;
  } catch (const Error& e) {
    throw errorInFile(name, e.what());
  } catch (const std::exception& e) {
    throw errorInFile(name, "bad field: " + plainJsonError(e.what()));
  }
}

CameraPath CameraPath::load(const std::filesystem::path& file) {
  return parse(readSmallFile(file), file.string());
}

CameraPath CameraPath::load(const std::filesystem::path& file, const glm::dvec3& lo, const glm::dvec3& hi) {
  const CameraPath p = load(file);
  try {
    return p.resolve(lo, hi);
  } catch (const Error& e) {
    throw errorInFile(file.string(), e.what());
  }
}

std::string CameraPath::toJson() const {
  nlohmann::json k = nlohmann::json::array();
  for (const auto& c : keys)
    k.push_back({{"t", c.t}, {"eye", {c.eye.x, c.eye.y, c.eye.z}}, {"target", {c.target.x, c.target.y, c.target.z}},
                 {"up", {c.up.x, c.up.y, c.up.z}}});
  nlohmann::json j{{"fov_y_deg", fovYDeg}, {"keyframes", k}};
  if (boundsSpace) j["space"] = "bounds";
  return j.dump(2) + "\n";
}

CameraPath CameraPath::resolve(const glm::dvec3& lo, const glm::dvec3& hi) const {
  if (!boundsSpace) return *this;
  CameraPath p = *this;
  p.boundsSpace = false;
  // A flat box (a plane, a line: thinner than a millionth of its largest side) keeps
  // that millionth along its flat axes, and any box some room at its distance from
  // the origin, so that a keyframe off the box along a flat axis still lies off it.
  // (Thin boxes, a terrain's, map as they always did.)
  const glm::dvec3 d = hi - lo;
  const double far = std::max(maxAbs(lo), maxAbs(hi));
  const glm::dvec3 e = glm::max(d, glm::dvec3(std::max(std::max({d.x, d.y, d.z}) * 1e-6, 1e-12 * std::max(1.0, far))));
  for (std::size_t i = 0; i < p.keys.size(); ++i) {
    CameraKey& k = p.keys[i];
    k.eye = lo + k.eye * e;
    k.target = lo + k.target * e;
    if (const std::string bad = cameraFrameProblem(k.eye, k.target, k.up); !bad.empty())
      throw Error("keyframe " + std::to_string(i) + ", mapped into the scene's bounds (\"space\": \"bounds\"): " + bad);
  }
  return p;
}

CameraPath CameraPath::orbit(const glm::dvec3& lo, const glm::dvec3& hi, double seconds, double fovYDeg,
                              double distanceScale) {
  CameraPath p;
  p.fovYDeg = fovYDeg;
  const glm::dvec3 c = 0.5 * (lo + hi);
  const double radius = boxRadius(lo, hi);
  const double dist = radius / std::sin(fovYDeg * 0.5 * 3.14159265358979323846 / 180.0) * 1.05 * distanceScale;
  const int n = 24;
  for (int k = 0; k <= n; ++k) {
    const double f = double(k) / n, a = 2.0 * 3.14159265358979323846 * f;
    const double e = (25.0 + 10.0 * std::sin(a * 2.0)) * 3.14159265358979323846 / 180.0;
    CameraKey key;
    key.t = seconds * f;
    key.eye = c + dist * glm::dvec3(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
    key.target = c;
    p.keys.push_back(key);
  }
  return p;
}

}  // namespace fv
