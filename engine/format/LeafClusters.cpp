#include <fv/format/LeafClusters.h>

#include <fv/format/LeafGrid.h>

#include <algorithm>

namespace fv {

namespace {

struct ClusterBuilder {
  const LeafView& leaf;
  std::vector<LeafCluster>& out;
  LeafCluster cur;
  bool open = false;

  void start(std::uint32_t first) {
    cur = LeafCluster{};
    cur.firstIndex = first;
    cur.lo[0] = cur.lo[1] = cur.lo[2] = kLeafGridMax;
    open = true;
  }
  void addVertex(std::uint32_t v) {
    const glm::uvec3 g = unpackLeafGrid(leaf.positions[v]);
    for (int a = 0; a < 3; ++a) {
      cur.lo[a] = std::min(cur.lo[a], g[a]);
      cur.hi[a] = std::max(cur.hi[a], g[a]);
    }
  }
  void finish(std::uint32_t end) {
    if (!open) return;
    cur.indexCount = end - cur.firstIndex;
    if (cur.triangles) out.push_back(cur);
    open = false;
  }
};

template <typename Index>
void clusterIndices(const LeafView& leaf, const Index* idx, std::uint32_t target, std::vector<LeafCluster>& out) {
  ClusterBuilder b{leaf, out, {}, false};
  const std::uint32_t n = leaf.indexCount;
  if (!leaf.strip) {
    for (std::uint32_t t = 0; t + 2 < n; t += 3) {
      if (!b.open) b.start(t);
      for (int k = 0; k < 3; ++k) b.addVertex(idx[t + k]);
      if (++b.cur.triangles >= target) b.finish(t + 3);
    }
    b.finish(n - n % 3);
    return;
  }
  const Index restart = static_cast<Index>(~Index(0));
  std::uint32_t stripStart = 0;  // index where the current strip began
  for (std::uint32_t i = 0; i < n; ++i) {
    if (idx[i] == restart) {
      // A strip ended: close the cluster here once it is big enough.
      if (b.open && b.cur.triangles >= target) b.finish(i + 1);
      stripStart = i + 1;
      continue;
    }
    if (!b.open) b.start(i);
    b.addVertex(idx[i]);
    const std::uint32_t run = i - stripStart + 1;  // indices of this strip so far
    if (run < 3) continue;
    ++b.cur.triangles;
    // A long strip: cut after triangle j = run - 3 when the next one, j + 1, is even,
    // and start the next cluster at that triangle's first index (two indices shared).
    if (b.cur.triangles >= 2 * target && (run - 2) % 2 == 0 && i + 1 < n && idx[i + 1] != restart) {
      b.finish(i + 1);
      b.start(i - 1);
      b.addVertex(idx[i - 1]);
      b.addVertex(idx[i]);
    }
  }
  b.finish(n);
}

}  // namespace

std::vector<LeafCluster> leafClusters(const LeafView& leaf, std::uint32_t triangles) {
  std::vector<LeafCluster> out;
  if (!leaf.indices || !leaf.positions || leaf.indexCount == 0) return out;
  const std::uint32_t target = std::max<std::uint32_t>(1, triangles);
  if (leaf.index32) clusterIndices(leaf, static_cast<const std::uint32_t*>(leaf.indices), target, out);
  else clusterIndices(leaf, static_cast<const std::uint16_t*>(leaf.indices), target, out);
  return out;
}

}  // namespace fv
