#include <fv/build/LeafBuilder.h>

#include <fv/build/ClusterOrder.h>
#include <fv/build/LeafSimplifier.h>
#include <fv/build/TriangleClipper.h>
#include <fv/format/Color.h>
#include <fv/format/LeafClusters.h>
#include <fv/format/LeafGrid.h>
#include <fv/format/LeafMeshCoding.h>
#include <fv/format/Octahedral.h>

#include <meshoptimizer.h>

#include <algorithm>
#include <unordered_map>

namespace fv {
namespace {

struct VertexKey {
  std::uint64_t pos;
  std::uint32_t normal, color;
  bool operator==(const VertexKey& o) const { return pos == o.pos && normal == o.normal && color == o.color; }
};
struct VertexKeyHash {
  std::size_t operator()(const VertexKey& k) const {
    std::uint64_t h = k.pos * 0x9E3779B97F4A7C15ull;
    h ^= (std::uint64_t(k.normal) << 32 | k.color) + 0x632BE59BD9B4E019ull + (h << 6) + (h >> 2);
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

std::uint32_t packColor(const glm::vec4& c) {
  auto b = [](float v) { return static_cast<std::uint8_t>(std::clamp(v, 0.0f, 255.0f) + 0.5f); };
  return packRgba(b(c.r), b(c.g), b(c.b), b(c.a));
}

}  // namespace

LeafResult buildLeaf(const LeafInput& in, const std::uint32_t* ids, std::size_t count, const Aabb& cell) {
  LeafResult out;
  LeafData& leaf = out.data;
  std::unordered_map<VertexKey, std::uint32_t, VertexKeyHash> welded;
  welded.reserve(count * 2);
  std::vector<std::uint32_t> indices;
  indices.reserve(count * 3);
  std::vector<ClipVertex> poly, scratch;
  poly.reserve(16);
  scratch.reserve(16);

  auto vertexId = [&](const ClipVertex& v) {
    const VertexKey key{packLeafPosition(v.p, in.quantStep), octEncode(v.n), packColor(v.c)};
    const auto [it, fresh] = welded.emplace(key, static_cast<std::uint32_t>(leaf.positions.size()));
    if (fresh) {
      leaf.positions.push_back(key.pos);
      leaf.normals.push_back(key.normal);
      leaf.colors.push_back(key.color);
    }
    return it->second;
  };

  for (std::size_t t = 0; t < count; ++t) {
    const StagedTriangle& tri = (*in.triangles)[ids[t]];
    ClipVertex orig[3];
    for (int k = 0; k < 3; ++k) {
      orig[k].p = glm::dvec3(tri.p[k][0], tri.p[k][1], tri.p[k][2]) + in.toTree;
      orig[k].n = octDecode(tri.n[k]);
      orig[k].c = glm::vec4(rgbaChannel(tri.c[k], 0), rgbaChannel(tri.c[k], 1), rgbaChannel(tri.c[k], 2),
                            rgbaChannel(tri.c[k], 3));
    }
    if (!clipToCell(orig, cell, poly, scratch)) continue;
    std::uint32_t id[16];
    const std::size_t n = std::min<std::size_t>(poly.size(), 16);
    for (std::size_t k = 0; k < n; ++k) id[k] = vertexId(poly[k]);
    for (std::size_t k = 1; k + 1 < n; ++k) {
      ++out.clippedTriangles;
      // Pieces that collapse on the grid are invisible: drop them.
      if (id[0] == id[k] || id[k] == id[k + 1] || id[0] == id[k + 1]) continue;
      indices.insert(indices.end(), {id[0], id[k], id[k + 1]});
    }
  }

  const std::size_t vcount = leaf.positions.size();
  std::vector<std::size_t> clusters;  // where each of the runtime's culling clusters starts, in indices
  if (!indices.empty()) {
    clusters = orderInClusters(indices, leaf.positions, kLeafClusterTriangles);
    for (std::size_t c = 0; c + 1 < clusters.size(); ++c)
      meshopt_optimizeVertexCache(indices.data() + clusters[c], indices.data() + clusters[c], clusters[c + 1] - clusters[c], vcount);
    // Vertex order follows first use: fetch locality for the GPU.
    std::vector<unsigned int> remap(vcount);
    const std::size_t unique = meshopt_optimizeVertexFetchRemap(remap.data(), indices.data(), indices.size(), vcount);
    meshopt_remapIndexBuffer(indices.data(), indices.data(), indices.size(), remap.data());
    std::vector<std::uint64_t> p(unique);
    std::vector<std::uint32_t> nn(unique), cc(unique);
    meshopt_remapVertexBuffer(p.data(), leaf.positions.data(), vcount, sizeof(std::uint64_t), remap.data());
    meshopt_remapVertexBuffer(nn.data(), leaf.normals.data(), vcount, sizeof(std::uint32_t), remap.data());
    meshopt_remapVertexBuffer(cc.data(), leaf.colors.data(), vcount, sizeof(std::uint32_t), remap.data());
    leaf.positions.swap(p);
    leaf.normals.swap(nn);
    leaf.colors.swap(cc);
  } else {
    leaf.positions.clear();
    leaf.normals.clear();
    leaf.colors.clear();
  }
  leaf.triangles = static_cast<std::uint32_t>(indices.size() / 3);
  if (in.levels) addLeafLevels(leaf, indices);
  leaf.indices = std::move(indices);
  if (in.allowStrips && !leaf.indices.empty()) {
    // One strip run per cluster, a restart between them, so the runtime's cut at the
    // first restart past kLeafClusterTriangles falls on the clusters' boundaries.
    std::vector<unsigned int> strip, part;
    for (std::size_t c = 0; c + 1 < clusters.size(); ++c) {
      const std::size_t n = clusters[c + 1] - clusters[c];
      part.resize(meshopt_stripifyBound(n));
      part.resize(meshopt_stripify(part.data(), leaf.indices.data() + clusters[c], n, leaf.positions.size(), kStripRestart32));
      if (!strip.empty() && !part.empty()) strip.push_back(kStripRestart32);
      strip.insert(strip.end(), part.begin(), part.end());
    }
    // Keep the strip only when smaller and describing the same triangles.
    std::uint32_t triangles = 0, run = 0;
    for (std::size_t k = 0; k < strip.size(); ++k) {
      if (strip[k] == kStripRestart32) run = 0;
      else if (++run >= 3) ++triangles;
    }
    if (strip.size() < leaf.indices.size() && triangles == leaf.triangles) {
      leaf.indices.assign(strip.begin(), strip.end());
      leaf.strip = true;
    }
  }
  // Triangles turned as the index codec gives them back, so that a leaf coded for
  // storage (LeafMeshCoding.h) reads back as built, whatever --compression says.
  if (!leaf.strip) rotateTrianglesAsCoded(leaf.indices);
  rotateTrianglesAsCoded(leaf.lodIndices);
  for (std::uint64_t p : leaf.positions) out.bounds.grow(unpackLeafPosition(p, in.quantStep));
  return out;
}

}  // namespace fv
