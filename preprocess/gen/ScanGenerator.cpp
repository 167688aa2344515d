// A statue-like scanned surface: one displaced cylinder r(theta, z) with a figure's
// profile (base, robe, arms, shoulders, neck, head), drapery folds and fine chisel
// marks — dense, mostly smooth, with shallow self-occlusion in the folds. The grid is
// W x H quads, 2WH triangles, W and H chosen so that 2WH is within 1/H of the target.

#include <fv/gen/Generators.h>
#include <fv/gen/Noise.h>

#include <fv/format/Color.h>

#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>

#include <cmath>

namespace fv {
namespace {

constexpr double kHeight = 260.0;  // units (think centimetres)

struct Statue {
  GradientNoise fine, folds, stone;
  explicit Statue(std::uint64_t seed) : fine(seed), folds(seed ^ 0xF01D), stone(seed ^ 0x570E) {}

  static double bump(double x, double c, double w) { return std::exp(-((x - c) * (x - c)) / (w * w)); }

  // Radius (relative to the height) at angle t and normalized height z in [0, 1].
  double radius(double t, double z) const {
    double r = 0.17 + 0.03 * bump(z, 0.05, 0.06)              // plinth
               - 0.025 * bump(z, 0.55, 0.12)                  // waist
               + 0.05 * bump(z, 0.78, 0.06)                   // shoulders
               - 0.11 * bump(z, 0.87, 0.03)                   // neck
               - 0.06 * bump(z, 0.93, 0.05) + 0.03 * bump(z, 0.94, 0.025);  // head
    r *= 1.0 + 0.22 * std::cos(2.0 * t);                      // wider than deep
    r += 0.03 * bump(z, 0.62, 0.14) * (bump(std::cos(t), 1.0, 0.25) + bump(std::cos(t), -1.0, 0.25));  // arms
    r *= 1.0 - 0.97 * bump(z, 1.0, 0.045);                    // crown closes
    const double envelope = 1.0 - bump(z, 0.9, 0.08);
    const float fz = static_cast<float>(z);
    r += envelope * 0.010 * std::sin(13.0 * t + 5.0 * z + 1.5 * folds(static_cast<float>(t), fz * 3.0f, 0.3f));
    r += envelope * 0.006 * folds.fbm(static_cast<float>(std::cos(t)) * 3.0f, static_cast<float>(std::sin(t)) * 3.0f, fz * 6.0f, 3);
    r += 0.0012 * fine.fbm(static_cast<float>(std::cos(t)) * 60.0f, static_cast<float>(std::sin(t)) * 60.0f, fz * 120.0f, 3);
    return std::fmax(r, 0.004);
  }

  glm::dvec3 position(double t, double z) const {
    const double r = radius(t, z);
    return kHeight * glm::dvec3(r * std::cos(t), r * std::sin(t), z);
  }

  std::uint32_t color(const glm::dvec3& p, double z) const {
    const float x = static_cast<float>(p.x / kHeight), y = static_cast<float>(p.y / kHeight),
                zz = static_cast<float>(z);
    const float vein = std::fabs(stone.fbm(x * 5.0f, y * 5.0f, zz * 5.0f, 4));
    const float v = vein < 0.04f ? 0.75f + 6.0f * vein : 1.0f;
    const float grime = 0.92f + 0.08f * stone(x * 30.0f, y * 30.0f, zz * 30.0f);
    const float s = v * grime;
    return packRgba(unitToByte(0.90f * s), unitToByte(0.86f * s), unitToByte(0.79f * s));
  }
};

}  // namespace

void generateScan(const GenOptions& options, MeshBuilder& out) {
  const Statue statue(options.seed);
  const double half = std::fmax(1.0, static_cast<double>(options.triangles) / 2.0);
  // About as many rows as columns (height ~ circumference).
  const auto H = static_cast<std::uint64_t>(std::max(1.0, std::round(std::sqrt(half))));
  const auto W = static_cast<std::uint64_t>(std::max(3.0, std::round(half / static_cast<double>(H))));
  const double dt = 2.0 * glm::pi<double>() / static_cast<double>(W);
  const double dz = 1.0 / static_cast<double>(H);

  const std::uint64_t base = out.vertexCount();
  for (std::uint64_t j = 0; j <= H; ++j) {
    const double z = static_cast<double>(j) * dz;
    for (std::uint64_t i = 0; i < W; ++i) {
      const double t = static_cast<double>(i) * dt;
      const glm::dvec3 p = statue.position(t, z);
      // Normal from the parametric derivatives (outward: dP/dt x dP/dz).
      const double et = dt * 0.5, ez = dz * 0.5;
      const glm::dvec3 pt = statue.position(t + et, z) - statue.position(t - et, z);
      const glm::dvec3 pz = statue.position(t, std::fmin(1.0, z + ez)) - statue.position(t, std::fmax(0.0, z - ez));
      glm::dvec3 n = glm::cross(pt, pz);
      const double len = glm::length(n);
      n = len > 0.0 ? n / len : glm::dvec3(std::cos(t), std::sin(t), 0.0);
      out.addVertex(p, glm::vec3(n), statue.color(p, z));
    }
  }
  for (std::uint64_t j = 0; j < H; ++j)
    for (std::uint64_t i = 0; i < W; ++i) {
      const std::uint64_t i1 = (i + 1) % W;
      const std::uint64_t a = base + j * W + i, b = base + j * W + i1;
      const std::uint64_t c = base + (j + 1) * W + i, d = base + (j + 1) * W + i1;
      out.addFace(a, b, d);
      out.addFace(a, d, c);
    }
}

}  // namespace fv
