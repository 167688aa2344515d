// Richtmyer–Meshkov-like mixing layer: the zero set of
//   f(p) = (z - 1/2) - A env(z) n(warp(p))
// where n is fractal gradient noise, warp a low-frequency domain distortion (the
// swirls of turbulent mixing) and env a bell around the interface. Inside the layer
// the noise outweighs the stratification and the surface turns sponge-like: high
// genus, holes, detached droplets, large depth complexity. Polygonized with marching
// cubes; the triangle count is met by counting first, then trimming the domain along
// x to whole cells.

#include <fv/gen/Generators.h>
#include <fv/gen/MarchingCubes.h>
#include <fv/gen/Noise.h>

#include <fv/format/Color.h>

#include <glm/geometric.hpp>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <memory>

namespace fv {
namespace {

constexpr double kWorldSize = 100.0;   // the unit cube maps to 100 units
constexpr float kAmplitude = 0.30f;    // noise weight at the interface
constexpr float kLayerHalf = 0.17f;    // 1/e half-thickness of the mixing layer
constexpr float kStratification = 0.35f;  // weight of (z - 1/2): small makes the layer sponge-like
constexpr float kNoiseBound = 2.0f;    // |fbm| stays below this

struct MixingField {
  GradientNoise noise, warp, dye;
  explicit MixingField(std::uint64_t seed) : noise(seed), warp(seed ^ 0x5157), dye(seed ^ 0xD7E) {}

  float envelope(float z) const {
    const float t = (z - 0.5f) / kLayerHalf;
    return std::exp(-t * t);
  }
  // True where the noise cannot reach zero: the slice is all one sign.
  bool trivial(float z) const {
    return kStratification * std::fabs(z - 0.5f) > kAmplitude * envelope(z) * kNoiseBound * 1.05f;
  }

  float operator()(float x, float y, float z) const {
    const float env = envelope(z);
    if (kStratification * std::fabs(z - 0.5f) > kAmplitude * env * kNoiseBound * 1.05f)
      return kStratification * (z - 0.5f);
    const float wx = warp(x * 2.1f, y * 2.1f, z * 2.1f);
    const float wy = warp(x * 2.1f + 31.4f, y * 2.1f, z * 2.1f);
    const float wz = warp(x * 2.1f, y * 2.1f - 27.2f, z * 2.1f);
    const float s = 6.0f;
    const float n = noise.fbm((x + 0.15f * wx) * s, (y + 0.15f * wy) * s, (z + 0.10f * wz) * s * 1.4f, 5, 0.55f);
    return kStratification * (z - 0.5f) - kAmplitude * env * n;
  }

  // Heavy fluid below (deep blue), light above (warm white), dye streaks between.
  std::uint32_t color(float x, float y, float z) const {
    float t = (z - 0.5f) / (2.0f * kLayerHalf) + 0.5f + 0.35f * dye.fbm(x * 3.0f, y * 3.0f, z * 3.0f, 3);
    t = std::fmin(1.0f, std::fmax(0.0f, t));
    const glm::vec3 heavy(0.10f, 0.25f, 0.65f), mid(0.85f, 0.45f, 0.15f), light(0.95f, 0.90f, 0.80f);
    const glm::vec3 c = t < 0.5f ? glm::mix(heavy, mid, t * 2.0f) : glm::mix(mid, light, t * 2.0f - 1.0f);
    const float streak = 0.85f + 0.15f * dye(x * 40.0f, y * 40.0f, z * 40.0f);
    return packRgba(unitToByte(c.r * streak), unitToByte(c.g * streak), unitToByte(c.b * streak));
  }
};

McSliceFn sliceSampler(const MixingField& field, const McGrid& g) {
  return [&field, g](int k, float* values) {
    const float z = static_cast<float>((g.origin.z + k * g.spacing) / kWorldSize);
    const std::size_t n = static_cast<std::size_t>(g.nx) * g.ny;
    if (field.trivial(z)) {
      std::fill(values, values + n, kStratification * (z - 0.5f));
      return;
    }
    tbb::parallel_for(0, g.ny, [&](int j) {
      const float y = static_cast<float>((g.origin.y + j * g.spacing) / kWorldSize);
      for (int i = 0; i < g.nx; ++i) {
        const float x = static_cast<float>((g.origin.x + i * g.spacing) / kWorldSize);
        float v = field(x, y, z);
        if (v == 0.0f) v = 1e-9f;  // keeps surface vertices off grid corners
        values[static_cast<std::size_t>(j) * g.nx + i] = v;
      }
    });
  };
}

McGrid gridFor(int resolution) {
  McGrid g;
  g.nx = g.ny = g.nz = resolution + 1;
  g.spacing = kWorldSize / resolution;
  return g;
}

std::uint64_t total(const std::vector<std::uint64_t>& v) {
  std::uint64_t s = 0;
  for (auto x : v) s += x;
  return s;
}

}  // namespace

void generateIsosurface(const GenOptions& options, MeshBuilder& out) {
  std::unique_ptr<tbb::global_control> limit;
  if (options.threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, options.threads);
  const MixingField field(options.seed);
  const double target = static_cast<double>(options.triangles);

  // Triangle count grows as resolution squared once the finest noise is resolved:
  // estimate at a coarse grid, then count for real and trim.
  // Aim a few percent over the target so the trim along x stays small.
  int res = 48;
  std::vector<std::uint64_t> columns = mcCountPerColumn(gridFor(res), sliceSampler(field, gridFor(res)));
  for (int attempt = 0; attempt < 6; ++attempt) {
    const double have = static_cast<double>(std::max<std::uint64_t>(1, total(columns)));
    if (attempt > 0 && have >= target && have <= target * 1.08) break;
    const int next = std::max(4, static_cast<int>(std::ceil(res * std::sqrt(target * 1.03 / have))));
    if (next == res) {
      if (have >= target) break;
      ++res;
    } else {
      res = next;
    }
    const McGrid g = gridFor(res);
    columns = mcCountPerColumn(g, sliceSampler(field, g));
  }
  // Whole columns while they fit, then the next column cell by cell.
  int xCells = 0;
  std::uint64_t sum = 0;
  while (xCells < static_cast<int>(columns.size()) && sum + columns[xCells] <= options.triangles)
    sum += columns[xCells++];
  const std::uint64_t partial = options.triangles - sum;

  const McGrid g = gridFor(res);
  const double h = g.spacing * 0.5;
  auto vertex = [&](const glm::dvec3& p) {
    const float x = static_cast<float>(p.x / kWorldSize), y = static_cast<float>(p.y / kWorldSize),
                z = static_cast<float>(p.z / kWorldSize);
    const float e = static_cast<float>(h / kWorldSize);
    const glm::vec3 grad(field(x + e, y, z) - field(x - e, y, z), field(x, y + e, z) - field(x, y - e, z),
                         field(x, y, z + e) - field(x, y, z - e));
    const float len = glm::length(grad);
    const glm::vec3 n = len > 0.0f && std::isfinite(len) ? grad / len : glm::vec3(0, 0, 1);
    return out.addVertex(p, n, field.color(x, y, z));
  };
  mcExtract(g, xCells, partial, sliceSampler(field, g), vertex, out);
}

}  // namespace fv
