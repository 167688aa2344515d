#pragma once
// A model file staged into memory, as the readers' tests look at it.

#include <fv/core/Error.h>
#include <fv/format/Octahedral.h>
#include <fv/image/Image.h>
#include <fv/stage/InputFormat.h>
#include <fv/stage/Stager.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace fv::test {

struct Staged {
  MemorySoup soup;
  StageCounts counts;
  std::vector<std::string> warnings;
};

// Reads `path` as fv-build would (its format by content and extension).
inline Staged stage(const std::filesystem::path& path, const StlReadOptions& stl = {}) {
  Staged s;
  Stager stager(s.soup);
  stageInput(path, stager, {}, stl);
  s.counts = stager.totals();
  s.warnings = stager.warnings();
  return s;
}

// What `read` (called with the stager) stages, as input `name` of `format`: the
// readers' memory entry points.
template <class Read>
Staged stageWith(const std::string& name, const std::string& format, Read&& read) {
  Staged s;
  Stager stager(s.soup);
  stager.beginInput(name, format);
  read(stager);
  stager.endInput();
  s.counts = stager.totals();
  s.warnings = stager.warnings();
  return s;
}

// The message of the fv::Error `f` throws, or "" when it throws none.
template <class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// A closed cylinder of `sides` facets round, radius 1 from z = 0 to 1, capped, as a
// soup (each triangle its own corners, wound outwards): its sides smooth, its rims
// creases of 90 degrees. Four triangles a side: two of the wall, one of each cap.
using SoupTriangle = std::array<std::array<float, 3>, 3>;
inline std::vector<SoupTriangle> soupCylinder(int sides) {
  std::vector<SoupTriangle> f;
  const auto at = [&](int i, float z) {
    const double a = 2.0 * 3.14159265358979 * (i % sides) / sides;
    return std::array<float, 3>{static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), z};
  };
  for (int i = 0; i < sides; ++i) {
    f.push_back({at(i, 0), at(i + 1, 0), at(i + 1, 1)});
    f.push_back({at(i, 0), at(i + 1, 1), at(i, 1)});
    f.push_back({std::array<float, 3>{0, 0, 1}, at(i, 1), at(i + 1, 1)});
    f.push_back({std::array<float, 3>{0, 0, 0}, at(i + 1, 0), at(i, 0)});
  }
  return f;
}

// A soup's vertex lines ("x y z", three a triangle) and then its face lines ("3 a b
// c"), as the text formats OFF and PLY have them after their headers.
inline std::string soupVerticesThenFaces(const std::vector<SoupTriangle>& tris) {
  std::string text;
  for (const auto& t : tris)
    for (const auto& v : t) text += std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (std::size_t i = 0; i < tris.size(); ++i)
    text += "3 " + std::to_string(3 * i) + " " + std::to_string(3 * i + 1) + " " + std::to_string(3 * i + 2) + "\n";
  return text;
}

// The worst angle, in degrees, between a soup cylinder's wall corners' staged normals
// and the surface's (radial); its caps' corners must keep the caps' own.
inline double worstWallDegrees(const Staged& s) {
  double worst = 0.0;
  for (std::size_t i = 0; i < s.soup.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const auto& t = s.soup.triangles[i];
      const glm::vec3 normal = octDecode(t.n[k]);
      if (i % 4 >= 2) {
        worst = std::max(worst, std::acos(std::min(1.0, double(std::abs(normal.z)))) * 180.0 / 3.14159265358979);
        continue;
      }
      const glm::dvec3 p = s.soup.origin() + glm::dvec3(t.p[k][0], t.p[k][1], t.p[k][2]);
      const glm::vec3 radial = glm::normalize(glm::vec3(p.x, p.y, 0.0));
      worst = std::max(worst, std::acos(std::min(1.0, double(glm::dot(normal, radial)))) * 180.0 / 3.14159265358979);
    }
  return worst;
}

// A staged triangle's face normal (unit, by its winding).
inline glm::vec3 faceNormal(const StagedTriangle& t) {
  const auto p = [&](int k) { return glm::vec3(t.p[k][0], t.p[k][1], t.p[k][2]); };
  return glm::normalize(glm::cross(p(1) - p(0), p(2) - p(0)));
}

// The staged normal of a triangle's corner at (x, y) (any z), or zero where it has none.
inline glm::vec3 cornerNormalAt(const StagedTriangle& t, float x, float y) {
  for (int k = 0; k < 3; ++k)
    if (t.p[k][0] == x && t.p[k][1] == y) return octDecode(t.n[k]);
  return glm::vec3(0.0f);
}

// The largest angle, in degrees, between a corner's staged normal and its face's.
inline double worstFaceDegrees(const Staged& s) {
  double worst = 0.0;
  for (const auto& t : s.soup.triangles)
    for (int k = 0; k < 3; ++k) {
      const double d = glm::dot(octDecode(t.n[k]), faceNormal(t));
      worst = std::max(worst, std::acos(std::clamp(d, -1.0, 1.0)) * 180.0 / 3.14159265358979);
    }
  return worst;
}

// A staged triangle's three corners' colours, to compare at once.
using Corners = std::array<std::uint32_t, 3>;
inline Corners cornerColours(const StagedTriangle& t) { return {t.c[0], t.c[1], t.c[2]}; }

// Base64, for data URIs (glTF's embedded buffers).
inline std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8 | (unsigned char)in[i + 2];
    out += {t[v >> 18], t[(v >> 12) & 63], t[(v >> 6) & 63], t[v & 63]};
  }
  if (i + 1 == in.size()) {
    const unsigned v = (unsigned char)in[i] << 16;
    out += {t[v >> 18], t[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == in.size()) {
    const unsigned v = (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8;
    out += {t[v >> 18], t[(v >> 12) & 63], t[(v >> 6) & 63], '='};
  }
  return out;
}

// The readers' texture tests' image: 2 x 2 texels, red top left, green top right,
// blue bottom left, white bottom right.
inline Image fourTexels() {
  Image tex(2, 2);
  tex.at(0, 0) = {1, 0, 0, 1};
  tex.at(1, 0) = {0, 1, 0, 1};
  tex.at(0, 1) = {0, 0, 1, 1};
  tex.at(1, 1) = {1, 1, 1, 1};
  return tex;
}

}  // namespace fv::test
