#include "../../support/TestUtil.h"

#include <fv/format/Checksum.h>
#include <fv/gen/Generators.h>
#include <fv/gen/HardCaseInjector.h>

#include <gtest/gtest.h>
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/geometric.hpp>

#include <cmath>

namespace {

// Counts and hashes what a generator emits.
struct Digest final : fv::MeshBuilder {
  std::uint64_t v = 0, f = 0;
  std::uint32_t crc = 0;
  bool finite = true, unitNormals = true;
  glm::dvec3 lo{1e300}, hi{-1e300};
  std::uint64_t addVertex(const glm::dvec3& p, const glm::vec3& n, std::uint32_t c) override {
    crc = fv::crc32c(&p, sizeof p, crc);
    crc = fv::crc32c(&c, sizeof c, crc);
    finite = finite && std::isfinite(p.x + p.y + p.z);
    unitNormals = unitNormals && std::fabs(glm::length(n) - 1.0f) < 1e-3f;
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
    return v++;
  }
  void addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) override {
    const std::uint64_t k[3] = {a, b, c};
    crc = fv::crc32c(k, sizeof k, crc);
    ++f;
  }
  std::uint64_t vertexCount() const override { return v; }
  std::uint64_t faceCount() const override { return f; }
};

Digest run(const std::string& kind, std::uint64_t n, std::uint64_t seed) {
  Digest d;
  fv::GenOptions o;
  o.triangles = n;
  o.seed = seed;
  fv::generate(kind, o, d);
  return d;
}

}  // namespace

TEST(Generators, HitTheTriangleCountWithinOnePercent) {
  for (const auto& kind : fv::generatorKinds())
    for (std::uint64_t n : {20000ull, 150000ull}) {
      const Digest d = run(kind, n, 7);
      EXPECT_NEAR(double(d.f), double(n), 0.01 * n) << kind << " " << n;
      EXPECT_TRUE(d.finite) << kind;
      EXPECT_TRUE(d.unitNormals) << kind;
      EXPECT_GT(glm::length(d.hi - d.lo), 1.0) << kind;
    }
}

TEST(Generators, DeterministicPerSeed) {
  for (const auto& kind : fv::generatorKinds()) {
    const Digest a = run(kind, 30000, 11), b = run(kind, 30000, 11), c = run(kind, 30000, 12);
    EXPECT_EQ(a.crc, b.crc) << kind;
    EXPECT_EQ(a.f, b.f) << kind;
    EXPECT_NE(a.crc, c.crc) << kind;
  }
}

TEST(Generators, TinyCountsStillWork) {
  for (const auto& kind : fv::generatorKinds())
    for (std::uint64_t n : {1ull, 2ull, 13ull, 300ull}) {
      const Digest d = run(kind, n, 1);
      EXPECT_GE(d.f, 1u) << kind << " " << n;
      EXPECT_LE(double(d.f), 2.0 * n + 8) << kind << " " << n;
    }
}

TEST(HardCaseInjector, ExactCountsSpreadThroughTheStream) {
  Digest out;
  fv::HardCaseInjector inj(out, 100000, 0.1, 0.01, 5);
  EXPECT_EQ(inj.goodFaces(), 89000u);
  fv::GenOptions o;
  o.triangles = inj.goodFaces();
  fv::generate("assembly", o, inj);
  inj.finish();
  const auto& c = inj.injected();
  EXPECT_EQ(c.repeatedVertex + c.collinear + c.duplicate, 10000u);
  EXPECT_EQ(c.nonfinite, 1000u);
  EXPECT_LE(std::max({c.repeatedVertex, c.collinear, c.duplicate}) - std::min({c.repeatedVertex, c.collinear, c.duplicate}), 1u);
  EXPECT_EQ(out.f, 100000u);
}
