#include <fv/format/VoxelClusters.h>

#include <algorithm>

namespace fv {

std::vector<VoxelCluster> voxelClusters(const std::uint8_t* payload, const InnerView& view, std::uint32_t voxels) {
  std::vector<VoxelCluster> out;
  if (!payload) return out;
  const std::uint32_t size = std::max<std::uint32_t>(1, voxels);
  for (std::uint32_t c = 0; c < 3; ++c) {
    const VoxelStreams& s = view.cls[c];
    const std::uint8_t* pos = payload + s.positionsOffset;  // 3 little-endian unorm16 per voxel
    for (std::uint32_t first = 0; first < s.count; first += size) {
      VoxelCluster k;
      k.cls = c;
      k.first = first;
      k.count = std::min(size, s.count - first);
      k.lo[0] = k.lo[1] = k.lo[2] = 0xFFFF;
      for (std::uint32_t i = first; i < first + k.count; ++i)
        for (int a = 0; a < 3; ++a) {
          const std::uint8_t* p = pos + std::size_t(i) * 6 + 2 * a;
          const std::uint16_t q = static_cast<std::uint16_t>(p[0] | (p[1] << 8));
          k.lo[a] = std::min(k.lo[a], q);
          k.hi[a] = std::max(k.hi[a], q);
        }
      out.push_back(k);
    }
  }
  return out;
}

}  // namespace fv
