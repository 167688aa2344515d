#include <fv/build/ShaderFit.h>
#include <fv/core/Random.h>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <cmath>

namespace {

glm::vec3 randomUnit(fv::Rng& r) {
  const float z = r.uniform(-1, 1), a = r.uniform(0, 6.2831853f), s = std::sqrt(1 - z * z);
  return {s * std::cos(a), s * std::sin(a), z};
}

fv::Sample sample(const glm::vec3& p, const glm::vec3& geometricNormal, const glm::vec3& d, const glm::vec3& c) {
  fv::Sample s{};
  const bool front = glm::dot(geometricNormal, d) < 0.0f;
  const glm::vec3 o = front ? geometricNormal : -geometricNormal;
  for (int a = 0; a < 3; ++a) {
    s.p[a] = p[a];
    s.o[a] = o[a];
    s.d[a] = d[a];
    s.c[a] = c[a];
  }
  s.front = front;
  return s;
}

// Samples of the plane through the origin with normal n, seen from its front half
// space (and from behind too when `bothSides`), colours per side.
std::vector<fv::Sample> planeSamples(const glm::vec3& n, const glm::vec3& front, const glm::vec3& back, bool bothSides,
                                     int count, std::uint64_t seed) {
  fv::Rng r(seed);
  const glm::vec3 u = glm::normalize(glm::cross(n, std::fabs(n.z) < 0.9f ? glm::vec3(0, 0, 1) : glm::vec3(1, 0, 0)));
  const glm::vec3 v = glm::cross(n, u);
  std::vector<fv::Sample> out;
  while (int(out.size()) < count) {
    glm::vec3 d = randomUnit(r);
    const bool fromFront = glm::dot(d, n) < 0.0f;
    if (!fromFront && !bothSides) continue;
    const glm::vec3 p = r.uniform(-0.5f, 0.5f) * u + r.uniform(-0.5f, 0.5f) * v;
    out.push_back(sample(p, n, d, fromFront ? front : back));
  }
  return out;
}

std::vector<const fv::Sample*> ptrs(const std::vector<fv::Sample>& s) {
  std::vector<const fv::Sample*> p;
  for (const auto& x : s) p.push_back(&x);
  return p;
}

// Colour depends on the dominant view axis (red along x, green y, blue z): what K1
// cannot express. Directions clearly along one axis only, from 3000 tries.
const glm::vec3 axisColor[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
std::vector<fv::Sample> viewDependentSamples() {
  fv::Rng r(4);
  std::vector<fv::Sample> s;
  for (int i = 0; i < 3000; ++i) {
    const glm::vec3 d = randomUnit(r);
    const glm::vec3 a = glm::abs(d);
    const int ax = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
    if (a[ax] < 0.95f) continue;
    s.push_back(sample(randomUnit(r) * 0.3f, -d, d, axisColor[ax]));
  }
  return s;
}

void expectSane(const fv::VoxelFit& f) {
  auto unit = [](const glm::vec3& n) { return std::fabs(glm::length(n) - 1.0f) < 1e-3f; };
  auto color = [](const glm::vec3& c) {
    return std::isfinite(c.r + c.g + c.b) && c.r >= 0 && c.g >= 0 && c.b >= 0 && c.r <= 1 && c.g <= 1 && c.b <= 1;
  };
  for (double e : f.error) EXPECT_TRUE(std::isfinite(e));
  EXPECT_TRUE(std::isfinite(f.position.x + f.position.y + f.position.z));
  if (f.cls == 2) {
    for (int k = 0; k < 6; ++k) {
      EXPECT_TRUE(unit(f.k2.normal[k]));
      EXPECT_TRUE(color(f.k2.color[k]));
    }
  } else {
    EXPECT_TRUE(unit(f.k1.normal));
    EXPECT_TRUE(color(f.k1.front));
    EXPECT_TRUE(color(f.k1.back));
  }
}

}  // namespace

TEST(ShaderFit, K1aRecoversPlaneNormalAndColour) {
  const glm::vec3 n = glm::normalize(glm::vec3(0.3f, -0.5f, 0.8f)), c(0.8f, 0.4f, 0.1f);
  const auto s = planeSamples(n, c, c, false, 200, 1);
  const fv::K1Shader k = fv::fitK1a(ptrs(s).data(), s.size());
  EXPECT_GT(glm::dot(k.normal, n), 0.9999f);
  EXPECT_LT(glm::length(k.front - c), 1e-5f);
  EXPECT_LT(glm::length(k.back - c), 1e-5f);  // never seen from behind: borrows the front
}

TEST(ShaderFit, TwoSidedSheetKeepsBothMaterials) {
  const glm::vec3 n(0, 0, 1), red(1, 0, 0), blue(0, 0, 1);
  const auto s = planeSamples(n, red, blue, true, 400, 2);
  const fv::K1Shader k = fv::fitK1a(ptrs(s).data(), s.size());
  EXPECT_GT(std::fabs(k.normal.z), 0.9999f);
  const glm::vec3 frontColor = k.normal.z > 0 ? k.front : k.back, backColor = k.normal.z > 0 ? k.back : k.front;
  EXPECT_LT(glm::length(frontColor - red), 1e-5f);
  EXPECT_LT(glm::length(backColor - blue), 1e-5f);
  // Seen from above the red side faces the viewer.
  glm::vec3 albedo, shadeN;
  fv::evalK1(k, glm::vec3(0, 0, -1), &albedo, &shadeN);
  EXPECT_LT(glm::length(albedo - red), 1e-5f);
  EXPECT_GT(shadeN.z, 0.999f);
}

TEST(ShaderFit, K1bFindsThePlaneFromPositionsDespiteNoisyNormals) {
  const glm::vec3 n = glm::normalize(glm::vec3(1, 1, 0.2f));
  auto s = planeSamples(n, glm::vec3(0.5f), glm::vec3(0.5f), false, 300, 3);
  fv::Rng r(9);
  for (auto& x : s) {
    // Shading normals wobble by up to ~35 degrees (a bumpy surface); positions are exact.
    glm::vec3 o(x.o[0], x.o[1], x.o[2]);
    o = glm::normalize(o + 0.7f * randomUnit(r));
    if (glm::dot(o, glm::vec3(x.d[0], x.d[1], x.d[2])) > 0) o = -o;
    for (int a = 0; a < 3; ++a) x.o[a] = o[a];
  }
  const auto p = ptrs(s);
  const fv::K1Shader a = fv::fitK1a(p.data(), p.size());
  const fv::K1Shader b = fv::fitK1b(p.data(), p.size(), a.normal);
  EXPECT_GT(glm::dot(b.normal, n), 0.9999f);
  EXPECT_GT(glm::dot(b.normal, a.normal), 0.0f);
}

TEST(ShaderFit, K2RecoversViewDependentColour) {
  const std::vector<fv::Sample> s = viewDependentSamples();
  const auto p = ptrs(s);
  const fv::K2Shader k = fv::fitK2(p.data(), p.size());
  // Least squares through the renderer's blend: far better than per-slot averages
  // (which blur neighbouring slots into each other by ~0.06 here).
  for (int slot = 0; slot < 6; ++slot) EXPECT_LT(glm::length(k.color[slot] - axisColor[slot / 2]), 0.02f) << slot;
  const auto lights = fv::fitLights(8, 1);
  const fv::VoxelFit fit = fv::fitVoxel(s.data(), s.size(), lights, fv::FitOptions{}, 5);
  EXPECT_EQ(fit.cls, 2);
  expectSane(fit);
}

TEST(ShaderFit, AlbedoIsRefittedToTheShadingOfACurvedVoxel) {
  // A cylinder patch (normals spread 60 degrees either side of +z) of one colour, seen
  // from above: its mean normal faces the viewer more than the surface does on
  // average, so the mean colour lit by it is too bright; the refit darkens it.
  fv::Rng r(9);
  const glm::vec3 c(0.6f);
  std::vector<fv::Sample> s;
  while (s.size() < 400) {
    const glm::vec3 d = randomUnit(r);
    if (d.z > -0.3f) continue;
    const float a = r.uniform(-1.047f, 1.047f);
    const glm::vec3 n(std::sin(a), 0.0f, std::cos(a));
    if (glm::dot(n, d) >= 0.0f) continue;  // only the faces turned to the viewer are seen
    s.push_back(sample(glm::vec3(std::sin(a), r.uniform(-1, 1), std::cos(a)) * 0.1f, n, d, c));
  }
  const auto p = ptrs(s);
  const auto lights = fv::fitLights(8, 3);
  const fv::K1Shader mean = fv::fitK1a(p.data(), p.size());
  fv::K1Shader refit = mean;
  fv::fitAlbedo(&refit, p.data(), p.size(), lights);
  EXPECT_LT(glm::length(mean.normal - glm::vec3(0, 0, 1)), 0.05f);
  EXPECT_NEAR(mean.front.r, 0.6f, 1e-5f);
  EXPECT_LT(refit.front.r, 0.59f);
  // Halfway to the least-squares albedo under the fit's own measure: better than the
  // mean colour, and as much again toward it would be better still.
  const fv::K2Shader none{};
  const auto error = [&](const fv::K1Shader& k) { return fv::shaderError(0, k, none, p.data(), p.size(), lights); };
  EXPECT_LT(error(refit), 0.98 * error(mean));
  fv::K1Shader further = refit;
  further.front += refit.front - mean.front;
  EXPECT_LT(error(further), error(refit));

  // A planar voxel keeps its mean colour: there the normal is exact.
  const auto plane = planeSamples(glm::vec3(0, 1, 0), glm::vec3(0.3f, 0.5f, 0.7f), glm::vec3(0.9f), true, 300, 10);
  const auto pp = ptrs(plane);
  fv::K1Shader flat = fv::fitK1a(pp.data(), pp.size());
  fv::fitAlbedo(&flat, pp.data(), pp.size(), lights);
  EXPECT_LT(glm::length(flat.front - glm::vec3(0.3f, 0.5f, 0.7f)), 1e-4f);
  EXPECT_LT(glm::length(flat.back - glm::vec3(0.9f)), 1e-4f);
}

TEST(ShaderFit, K2NeedsEnoughSamplesToBeChosen) {
  // The view-dependent voxel (viewDependentSamples), with 20 samples: a
  // held-out test of 6 or so cannot tell six slots from noise, so K1 is kept.
  const std::vector<fv::Sample> s = viewDependentSamples();
  const auto lights = fv::fitLights(8, 1);
  const fv::FitOptions opt;
  ASSERT_EQ(opt.k2MinSamples, 32u);
  EXPECT_LT(fv::fitVoxel(s.data(), 20, lights, opt, 5).cls, 2);
  EXPECT_LT(fv::fitVoxel(s.data(), 31, lights, opt, 5).cls, 2);
  EXPECT_EQ(fv::fitVoxel(s.data(), 32, lights, opt, 5).cls, 2);
  EXPECT_EQ(fv::fitVoxel(s.data(), s.size(), lights, opt, 5).cls, 2);
}

TEST(ShaderFit, PlanarVoxelChoosesK1) {
  const auto s = planeSamples(glm::vec3(0, 1, 0), glm::vec3(0.6f), glm::vec3(0.6f), false, 300, 6);
  const fv::VoxelFit fit = fv::fitVoxel(s.data(), s.size(), fv::fitLights(8, 2), fv::FitOptions{}, 7);
  EXPECT_LT(fit.cls, 2);
  EXPECT_LT(fit.error[fit.cls], 1e-6);
  expectSane(fit);
}

TEST(ShaderFit, DegenerateSampleSetsGiveSaneShaders) {
  const auto lights = fv::fitLights(6, 3);
  const glm::vec3 c(0.2f, 0.7f, 0.3f);
  std::vector<std::vector<fv::Sample>> cases;
  cases.push_back({sample({0, 0, 0}, {0, 0, 1}, {0, 0, -1}, c)});                                  // one sample
  cases.push_back({sample({0, 0, 0}, {0, 0, 1}, {0, 0, -1}, c), sample({0, 0, 0}, {0, 0, -1}, {0, 0, 1}, c)});  // opposite normals
  {
    std::vector<fv::Sample> line;  // collinear hits
    for (int i = 0; i < 20; ++i) line.push_back(sample({i * 0.1f, 0, 0}, {0, 1, 0}, glm::normalize(glm::vec3(0.1f * (i % 3), -1, 0.2f)), c));
    cases.push_back(line);
  }
  {
    std::vector<fv::Sample> same;  // identical positions, all from one direction
    for (int i = 0; i < 30; ++i) same.push_back(sample({1, 1, 1}, {1, 0, 0}, {-1, 0, 0}, c));
    cases.push_back(same);
  }
  {
    std::vector<fv::Sample> mixed;  // normals cancelling out exactly
    for (int i = 0; i < 10; ++i) {
      mixed.push_back(sample({0, 0, i * 0.01f}, {1, 0, 0}, {-1, 0, 0}, c));
      mixed.push_back(sample({0, 0, i * 0.01f}, {-1, 0, 0}, {1, 0, 0}, c));
    }
    cases.push_back(mixed);
  }
  cases.push_back(planeSamples(glm::vec3(0, 0, 1), c, c, true, 50, 8));  // coplanar, both sides
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const fv::VoxelFit f = fv::fitVoxel(cases[i].data(), cases[i].size(), lights, fv::FitOptions{}, i);
    SCOPED_TRACE(i);
    expectSane(f);
    // Seen along a sampled direction, the fitted albedo is the sampled colour.
    glm::vec3 albedo, n;
    const glm::vec3 d(cases[i][0].d[0], cases[i][0].d[1], cases[i][0].d[2]);
    if (f.cls == 2) fv::evalK2(f.k2, d, &albedo, &n);
    else fv::evalK1(f.k1, d, &albedo, &n);
    EXPECT_LT(glm::length(albedo - c), 1e-4f);
    EXPECT_LE(glm::dot(n, d), 1e-4f);  // faces the viewer
  }
}
