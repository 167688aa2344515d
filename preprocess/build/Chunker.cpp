#include <fv/build/Chunker.h>

#include <fv/core/Error.h>
#include <fv/format/Checksum.h>

#include <algorithm>
#include <cstring>
#include <memory>

namespace fv {
namespace {

constexpr int kGrid = 64;

struct CellBox {
  int lo[3], hi[3];  // half-open cell ranges
};

class Histogram {
 public:
  explicit Histogram(const SoupHeader& h) : mCounts(std::size_t(kGrid) * kGrid * kGrid, 0) {
    for (int a = 0; a < 3; ++a) {
      mLo[a] = h.boundsMin[a];
      const double e = double(h.boundsMax[a]) - h.boundsMin[a];
      mScale[a] = e > 0 ? kGrid / e : 0.0;
    }
  }
  int cell(const StagedTriangle& t, int a) const {
    const double c = (double(t.p[0][a]) + t.p[1][a] + t.p[2][a]) / 3.0;
    return std::clamp(static_cast<int>((c - mLo[a]) * mScale[a]), 0, kGrid - 1);
  }
  std::size_t index(const StagedTriangle& t) const {
    return (std::size_t(cell(t, 2)) * kGrid + cell(t, 1)) * kGrid + cell(t, 0);
  }
  std::uint64_t& at(int x, int y, int z) { return mCounts[(std::size_t(z) * kGrid + y) * kGrid + x]; }
  std::uint64_t sum(const CellBox& b) {
    std::uint64_t s = 0;
    for (int z = b.lo[2]; z < b.hi[2]; ++z)
      for (int y = b.lo[1]; y < b.hi[1]; ++y)
        for (int x = b.lo[0]; x < b.hi[0]; ++x) s += at(x, y, z);
    return s;
  }
  std::vector<std::uint64_t> mCounts;

 private:
  double mLo[3], mScale[3];
};

// kd split of the grid until each part holds at most `limit` triangles (a single
// cell may hold more; it stays one chunk).
void splitCells(Histogram& h, const CellBox& b, std::uint64_t limit, std::vector<CellBox>& out) {
  const std::uint64_t total = h.sum(b);
  if (total == 0) return;
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (b.hi[a] - b.lo[a] > b.hi[axis] - b.lo[axis]) axis = a;
  if (total <= limit || b.hi[axis] - b.lo[axis] <= 1) {
    out.push_back(b);
    return;
  }
  // Slab counts along the axis; cut where the running sum passes half.
  std::uint64_t run = 0;
  int cut = b.lo[axis] + 1;
  for (int s = b.lo[axis]; s < b.hi[axis] - 1; ++s) {
    CellBox slab = b;
    slab.lo[axis] = s;
    slab.hi[axis] = s + 1;
    run += h.sum(slab);
    cut = s + 1;
    if (run * 2 >= total) break;
  }
  CellBox l = b, r = b;
  l.hi[axis] = cut;
  r.lo[axis] = cut;
  splitCells(h, l, limit, out);
  splitCells(h, r, limit, out);
}

}  // namespace

std::vector<ChunkFile> splitIntoChunks(const std::filesystem::path& soupPath, std::uint64_t chunkTris,
                                       const std::filesystem::path& dir) {
  SoupReader soup(soupPath);
  if (soup.count() <= chunkTris) return {{soupPath, soup.count()}};
  Histogram hist(soup.header());
  std::vector<StagedTriangle> buf(1 << 16);
  for (std::size_t n; (n = soup.read(buf.data(), buf.size())) > 0;)
    for (std::size_t i = 0; i < n; ++i) ++hist.mCounts[hist.index(buf[i])];
  std::vector<CellBox> parts;
  splitCells(hist, CellBox{{0, 0, 0}, {kGrid, kGrid, kGrid}}, chunkTris, parts);
  std::vector<std::uint16_t> owner(hist.mCounts.size(), 0);
  for (std::size_t k = 0; k < parts.size(); ++k)
    for (int z = parts[k].lo[2]; z < parts[k].hi[2]; ++z)
      for (int y = parts[k].lo[1]; y < parts[k].hi[1]; ++y)
        for (int x = parts[k].lo[0]; x < parts[k].hi[0]; ++x)
          owner[(std::size_t(z) * kGrid + y) * kGrid + x] = static_cast<std::uint16_t>(k);

  std::vector<std::unique_ptr<SoupWriter>> writers;
  std::vector<ChunkFile> chunks;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    chunks.push_back({dir / ("chunk-" + std::to_string(k) + ".fvs"), 0});
    writers.push_back(std::make_unique<SoupWriter>(chunks.back().path));
    writers.back()->setOrigin(soup.origin());
  }
  soup.rewind();
  for (std::size_t n; (n = soup.read(buf.data(), buf.size())) > 0;)
    for (std::size_t i = 0; i < n; ++i) writers[owner[hist.index(buf[i])]]->add(buf[i]);
  for (std::size_t k = 0; k < parts.size(); ++k) {
    writers[k]->finish();
    chunks[k].triangles = writers[k]->count();
  }
  return chunks;
}

std::uint64_t loadChunk(const ChunkFile& chunk, std::vector<StagedTriangle>& out, glm::dvec3* origin) {
  SoupReader r(chunk.path);
  *origin = r.origin();
  out.resize(r.count());
  std::size_t got = 0;
  while (got < out.size()) {
    const std::size_t n = r.read(out.data() + got, out.size() - got);
    if (n == 0) throw errorInFile(chunk.path.string(), "shorter than its header says");
    got += n;
  }
  // Canonical rotation (smallest vertex first), then sort by content.
  auto canonical = [](const StagedTriangle& t) {
    int first = 0;
    for (int k = 1; k < 3; ++k)
      if (std::memcmp(t.p[k], t.p[first], 12) < 0) first = k;
    StagedTriangle c;
    for (int k = 0; k < 3; ++k) {
      const int s = (first + k) % 3;
      std::memcpy(c.p[k], t.p[s], 12);
      c.n[k] = t.n[s];
      c.c[k] = t.c[s];
    }
    return c;
  };
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys(out.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    const StagedTriangle c = canonical(out[i]);
    const std::uint64_t h = (std::uint64_t(crc32c(&c, sizeof c)) << 32) | crc32c(&c, sizeof c, 0x9E3779B9u);
    keys[i] = {h, static_cast<std::uint32_t>(i)};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<std::uint8_t> drop(out.size(), 0);
  std::uint64_t removed = 0;
  for (std::size_t i = 1; i < keys.size(); ++i) {
    if (keys[i].first != keys[i - 1].first) continue;
    // Same hash: compare for real against every earlier one with this hash.
    for (std::size_t j = i; j-- > 0 && keys[j].first == keys[i].first;) {
      if (drop[keys[j].second]) continue;
      const StagedTriangle a = canonical(out[keys[i].second]), b = canonical(out[keys[j].second]);
      if (std::memcmp(&a, &b, sizeof a) == 0) {
        // Keep the first occurrence in file order.
        const std::uint32_t later = std::max(keys[i].second, keys[j].second);
        if (!drop[later]) {
          drop[later] = 1;
          ++removed;
        }
        break;
      }
    }
  }
  if (removed) {
    std::size_t w = 0;
    for (std::size_t i = 0; i < out.size(); ++i)
      if (!drop[i]) out[w++] = out[i];
    out.resize(w);
  }
  return removed;
}

}  // namespace fv
