#include "MeshModel.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <cstring>

namespace fv {

namespace {
struct WeldVertex {
  float p[3];
  std::uint32_t n, c;
};
static_assert(sizeof(WeldVertex) == 20);
}  // namespace

MeshModel weldSoup(const std::vector<StagedTriangle>& soup, const glm::dvec3& origin) {
  std::vector<WeldVertex> corners(soup.size() * 3);
  for (std::size_t t = 0; t < soup.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      WeldVertex& v = corners[t * 3 + k];
      std::memcpy(v.p, soup[t].p[k], sizeof v.p);
      v.n = soup[t].n[k];
      v.c = soup[t].c[k];
    }
  std::vector<unsigned> remap(corners.size());
  const std::size_t unique =
      meshopt_generateVertexRemap(remap.data(), nullptr, corners.size(), corners.data(), corners.size(), sizeof(WeldVertex));
  std::vector<WeldVertex> vertices(unique);
  meshopt_remapVertexBuffer(vertices.data(), corners.data(), corners.size(), sizeof(WeldVertex), remap.data());
  MeshModel m;
  m.origin = origin;
  m.indices.assign(remap.begin(), remap.end());
  m.positions.resize(unique);
  m.normals.resize(unique);
  m.colors.resize(unique);
  for (std::size_t i = 0; i < unique; ++i) {
    m.positions[i] = glm::vec3(vertices[i].p[0], vertices[i].p[1], vertices[i].p[2]);
    m.normals[i] = vertices[i].n;
    m.colors[i] = vertices[i].c;
  }
  return m;
}

MeshModel simplifyMesh(const MeshModel& mesh, std::size_t targetTriangles, Simplifier how) {
  std::vector<unsigned> out(mesh.indices.size());
  const std::size_t target = std::min(mesh.indices.size(), targetTriangles * 3);
  float error = 0.0f;
  std::size_t n = 0;
  if (mesh.indices.empty()) {
    n = 0;
  } else if (how == Simplifier::Simplify) {
    n = meshopt_simplify(out.data(), mesh.indices.data(), mesh.indices.size(), &mesh.positions[0].x, mesh.positions.size(),
                         sizeof(glm::vec3), target, 1.0f, 0, &error);
  } else {
    n = meshopt_simplifySloppy(out.data(), mesh.indices.data(), mesh.indices.size(), &mesh.positions[0].x,
                               mesh.positions.size(), sizeof(glm::vec3), target, 1.0f, &error);
  }
  out.resize(n);
  // Keep only the vertices still referenced.
  std::vector<unsigned> remap(mesh.positions.size());
  const std::size_t unique = meshopt_optimizeVertexFetchRemap(remap.data(), out.data(), out.size(), mesh.positions.size());
  MeshModel m;
  m.origin = mesh.origin;
  m.positions.resize(unique);
  m.normals.resize(unique);
  m.colors.resize(unique);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    if (remap[i] == ~0u) continue;
    m.positions[remap[i]] = mesh.positions[i];
    m.normals[remap[i]] = mesh.normals[i];
    m.colors[remap[i]] = mesh.colors[i];
  }
  m.indices.resize(out.size());
  for (std::size_t i = 0; i < out.size(); ++i) m.indices[i] = remap[out[i]];
  return m;
}

}  // namespace fv
