#include <fv/gen/MarchingCubes.h>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <map>
#include <set>
#include <vector>

namespace {

glm::vec3 corner(int c) { return {float(c & 1), float((c >> 1) & 1), float((c >> 2) & 1)}; }

// Collects faces and vertices in memory.
struct MemoryMesh final : fv::MeshBuilder {
  std::vector<glm::dvec3> v;
  std::vector<std::array<std::uint64_t, 3>> f;
  std::uint64_t addVertex(const glm::dvec3& p, const glm::vec3&, std::uint32_t) override {
    v.push_back(p);
    return v.size() - 1;
  }
  void addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) override { f.push_back({a, b, c}); }
  std::uint64_t vertexCount() const override { return v.size(); }
  std::uint64_t faceCount() const override { return f.size(); }
};

}  // namespace

TEST(MarchingCubes, EveryCaseUsesExactlyItsCrossingEdgesAndFacesOutward) {
  const auto& edges = fv::mcEdgeCorners();
  const auto& table = fv::mcCaseTable();
  EXPECT_TRUE(table[0].edges.empty());
  EXPECT_TRUE(table[255].edges.empty());
  for (int c = 1; c < 255; ++c) {
    std::set<int> used(table[c].edges.begin(), table[c].edges.end());
    for (int e = 0; e < 12; ++e) {
      const bool crossing = ((c >> edges[e][0]) & 1) != ((c >> edges[e][1]) & 1);
      EXPECT_EQ(crossing, used.count(e) == 1) << "case " << c << " edge " << e;
    }
    // Summed over the case, triangle normals point from inside to outside corners.
    glm::vec3 in(0), out(0);
    for (int k = 0; k < 8; ++k) ((c >> k) & 1 ? in : out) += corner(k);
    const int nin = __builtin_popcount(c);
    const glm::vec3 dir = out / float(8 - nin) - in / float(nin);
    float s = 0;
    const auto& t = table[c].edges;
    auto mid = [&](int e) { return 0.5f * (corner(edges[e][0]) + corner(edges[e][1])); };
    for (std::size_t k = 0; k < t.size(); k += 3)
      s += glm::dot(glm::cross(mid(t[k + 1]) - mid(t[k]), mid(t[k + 2]) - mid(t[k])), dir);
    if (glm::length(dir) > 1e-6f) {
      EXPECT_GT(s, 0.0f) << "case " << c;
    }
  }
}

TEST(MarchingCubes, SphereIsClosedAndManifold) {
  fv::McGrid g;
  g.nx = g.ny = g.nz = 24;
  g.origin = glm::dvec3(-1.15);
  g.spacing = 2.3 / 23;
  // Two overlapping blobs: saddles and ambiguous faces occur.
  auto field = [&](int k, float* values) {
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const glm::dvec3 p = g.origin + g.spacing * glm::dvec3(i, j, k);
        const double a = glm::length(p - glm::dvec3(-0.35, 0, 0)), b = glm::length(p - glm::dvec3(0.4, 0.1, 0));
        values[j * g.nx + i] = float(std::min(a - 0.55, b - 0.5) + 1e-7);
      }
  };
  MemoryMesh m;
  fv::mcExtract(g, g.nx - 1, 0, field, [&](const glm::dvec3& p) { return m.addVertex(p, {}, 0); }, m);
  ASSERT_GT(m.f.size(), 100u);
  // Closed, consistently oriented: every directed edge appears once, its reverse once.
  std::map<std::pair<std::uint64_t, std::uint64_t>, int> directed;
  for (const auto& f : m.f)
    for (int k = 0; k < 3; ++k) ++directed[{f[k], f[(k + 1) % 3]}];
  for (const auto& [e, n] : directed) {
    EXPECT_EQ(n, 1);
    EXPECT_EQ(directed.count({e.second, e.first}), 1u);
  }
  // Volume by the divergence theorem: positive (outward faces) and near the blobs'.
  double vol = 0;
  for (const auto& f : m.f) vol += glm::dot(m.v[f[0]], glm::cross(m.v[f[1]], m.v[f[2]])) / 6.0;
  EXPECT_GT(vol, 0.8);
  EXPECT_LT(vol, 1.3);
}

TEST(MarchingCubes, CountsMatchExtraction) {
  fv::McGrid g;
  g.nx = g.ny = g.nz = 16;
  auto field = [&](int k, float* values) {
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) values[j * g.nx + i] = float(std::sin(i * 0.7) + std::cos(j * 0.5) + k * 0.1 - 0.7);
  };
  const auto cols = fv::mcCountPerColumn(g, field);
  std::uint64_t total = 0;
  for (auto c : cols) total += c;
  MemoryMesh m;
  fv::mcExtract(g, g.nx - 1, 0, field, [&](const glm::dvec3& p) { return m.addVertex(p, {}, 0); }, m);
  EXPECT_EQ(m.f.size(), total);
  // A partial column meets an exact budget.
  MemoryMesh part;
  fv::mcExtract(g, 5, 7, field, [&](const glm::dvec3& p) { return part.addVertex(p, {}, 0); }, part);
  EXPECT_EQ(part.f.size(), cols[0] + cols[1] + cols[2] + cols[3] + cols[4] + 7);
}
