#include <fv/gen/MarchingCubes.h>

#include <glm/geometric.hpp>

#include <cmath>

namespace fv {
namespace {

glm::vec3 cornerPos(int c) { return {float(c & 1), float((c >> 1) & 1), float((c >> 2) & 1)}; }

struct Tables {
  std::array<std::array<std::uint8_t, 2>, 12> edgeCorners{};
  std::array<McCase, 256> cases{};

  Tables() {
    int edgeId[8][8];
    int e = 0;
    for (int a = 0; a < 8; ++a)
      for (int bit = 1; bit <= 4; bit <<= 1)
        if (!(a & bit)) {
          edgeCorners[e] = {static_cast<std::uint8_t>(a), static_cast<std::uint8_t>(a | bit)};
          edgeId[a][a | bit] = edgeId[a | bit][a] = e;
          ++e;
        }
    // Faces with corners counter-clockwise seen from outside the cube.
    int faces[6][4];
    for (int ax = 0; ax < 3; ++ax)
      for (int s = 0; s < 2; ++s) {
        const int u = (ax + 1) % 3, v = (ax + 2) % 3;
        const int uv[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
        for (int i = 0; i < 4; ++i) {
          const int k = s ? i : 3 - i;
          faces[ax * 2 + s][i] = (s << ax) | (uv[k][0] << u) | (uv[k][1] << v);
        }
      }
    for (int c = 0; c < 256; ++c) {
      auto inside = [c](int corner) { return (c >> corner) & 1; };
      int next[12];
      for (int& n : next) n = -1;
      for (const auto& f : faces)
        for (int i = 0; i < 4; ++i) {
          const int prev = (i + 3) % 4;
          if (!inside(f[i]) || inside(f[prev])) continue;
          int j = i;
          while (inside(f[(j + 1) % 4])) j = (j + 1) % 4;
          next[edgeId[f[prev]][f[i]]] = edgeId[f[j]][f[(j + 1) % 4]];
        }
      // Chain segments into loops and fan each loop.
      bool used[12] = {};
      std::vector<std::uint8_t> tris;
      for (int start = 0; start < 12; ++start) {
        if (next[start] < 0 || used[start]) continue;
        std::vector<int> loop;
        for (int x = start; !used[x]; x = next[x]) {
          used[x] = true;
          loop.push_back(x);
        }
        for (std::size_t k = 1; k + 1 < loop.size(); ++k) {
          tris.push_back(static_cast<std::uint8_t>(loop[0]));
          tris.push_back(static_cast<std::uint8_t>(loop[k]));
          tris.push_back(static_cast<std::uint8_t>(loop[k + 1]));
        }
      }
      cases[c].edges = std::move(tris);
    }
    // The walk fixes one handedness for every case; make it face the outside.
    const auto mid = [&](int edge) {
      return 0.5f * (cornerPos(edgeCorners[edge][0]) + cornerPos(edgeCorners[edge][1]));
    };
    const auto& t1 = cases[1].edges;  // only corner 0 inside
    const glm::vec3 n = glm::cross(mid(t1[1]) - mid(t1[0]), mid(t1[2]) - mid(t1[0]));
    if (glm::dot(n, glm::vec3(1.0f)) < 0.0f)
      for (auto& cs : cases)
        for (std::size_t k = 0; k + 2 < cs.edges.size(); k += 3) std::swap(cs.edges[k + 1], cs.edges[k + 2]);
  }
};

const Tables& tables() {
  static const Tables t;
  return t;
}

inline int caseIndex(const float* s0, const float* s1, int nx, int i, int j) {
  const float v[8] = {s0[j * nx + i],       s0[j * nx + i + 1],       s0[(j + 1) * nx + i], s0[(j + 1) * nx + i + 1],
                      s1[j * nx + i],       s1[j * nx + i + 1],       s1[(j + 1) * nx + i], s1[(j + 1) * nx + i + 1]};
  int c = 0;
  for (int k = 0; k < 8; ++k)
    if (v[k] < 0.0f) c |= 1 << k;
  return c;
}

}  // namespace

const std::array<std::array<std::uint8_t, 2>, 12>& mcEdgeCorners() { return tables().edgeCorners; }
const std::array<McCase, 256>& mcCaseTable() { return tables().cases; }

std::vector<std::uint64_t> mcCountPerColumn(const McGrid& g, const McSliceFn& slice) {
  const auto& cases = tables().cases;
  std::vector<std::uint64_t> counts(g.nx - 1, 0);
  std::vector<float> a(static_cast<std::size_t>(g.nx) * g.ny), b(a.size());
  slice(0, a.data());
  for (int k = 0; k + 1 < g.nz; ++k) {
    slice(k + 1, b.data());
    for (int j = 0; j + 1 < g.ny; ++j)
      for (int i = 0; i + 1 < g.nx; ++i) counts[i] += cases[caseIndex(a.data(), b.data(), g.nx, i, j)].edges.size() / 3;
    a.swap(b);
  }
  return counts;
}

void mcExtract(const McGrid& g, int xCells, std::uint64_t extraFaces, const McSliceFn& slice,
               const McVertexFn& vertex, MeshBuilder& out) {
  const auto& T = tables();
  const int nx = g.nx, ny = g.ny;
  constexpr std::uint64_t kNone = ~0ull;
  const std::size_t plane = static_cast<std::size_t>(nx) * ny;
  // Vertex ids on the grid edges of the current layer of cells: x and y edges on its
  // lower (0) and upper (1) slice, z edges between them.
  std::vector<std::uint64_t> xe[2], ye[2], ze(plane, kNone);
  for (int s = 0; s < 2; ++s) {
    xe[s].assign(plane, kNone);
    ye[s].assign(plane, kNone);
  }
  std::vector<float> v0(plane), v1(plane);
  slice(0, v0.data());
  xCells = std::min(xCells, nx - 1);
  if (xCells == nx - 1) extraFaces = 0;
  std::uint64_t extraUsed = 0;
  for (int k = 0; k + 1 < g.nz; ++k) {
    slice(k + 1, v1.data());
    const float* s[2] = {v0.data(), v1.data()};
    auto edgeVertex = [&](int i, int j, int ca, int cb) -> std::uint64_t {
      if (ca > cb) std::swap(ca, cb);
      const int bit = ca ^ cb;
      const int li = i + (ca & 1), lj = j + ((ca >> 1) & 1), lk = (ca >> 2) & 1;
      std::uint64_t* slot;
      if (bit == 1) slot = &xe[lk][static_cast<std::size_t>(lj) * nx + li];
      else if (bit == 2) slot = &ye[lk][static_cast<std::size_t>(lj) * nx + li];
      else slot = &ze[static_cast<std::size_t>(lj) * nx + li];
      if (*slot != kNone) return *slot;
      const int hi = li + (bit == 1), hj = lj + (bit == 2), hk = lk + (bit == 4);
      const float fa = s[lk][static_cast<std::size_t>(lj) * nx + li];
      const float fb = s[hk][static_cast<std::size_t>(hj) * nx + hi];
      double t = fa / static_cast<double>(fa - fb);
      if (!(t >= 0.0)) t = 0.0;
      if (t > 1.0) t = 1.0;
      const glm::dvec3 pa = g.origin + g.spacing * glm::dvec3(li, lj, k + lk);
      const glm::dvec3 pb = g.origin + g.spacing * glm::dvec3(hi, hj, k + hk);
      *slot = vertex(pa + t * (pb - pa));
      return *slot;
    };
    const int lastColumn = extraUsed < extraFaces ? xCells : xCells - 1;
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i <= lastColumn; ++i) {
        const auto& edges = T.cases[caseIndex(v0.data(), v1.data(), nx, i, j)].edges;
        if (i == xCells) {
          if (edges.empty() || extraUsed + edges.size() / 3 > extraFaces) continue;
          extraUsed += edges.size() / 3;
        }
        for (std::size_t t = 0; t < edges.size(); t += 3) {
          std::uint64_t id[3];
          for (int q = 0; q < 3; ++q) {
            const auto& ec = T.edgeCorners[edges[t + q]];
            id[q] = edgeVertex(i, j, ec[0], ec[1]);
          }
          out.addFace(id[0], id[1], id[2]);
        }
      }
    // The upper slice becomes the lower one.
    v0.swap(v1);
    xe[0].swap(xe[1]);
    ye[0].swap(ye[1]);
    std::fill(xe[1].begin(), xe[1].end(), kNone);
    std::fill(ye[1].begin(), ye[1].end(), kNone);
    std::fill(ze.begin(), ze.end(), kNone);
  }
}

}  // namespace fv
