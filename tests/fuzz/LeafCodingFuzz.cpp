// libFuzzer target for mesh-coded leaves (fuzz preset): a record's counts from the
// input's first 16 bytes, the coding from the rest. decodeLeafMesh must decode it or
// say what is wrong, and validateLeafPayload must then accept or refuse what came
// out; crashes, reads or writes out of bounds and UB are bugs. Seeds:
// `LeafCodingFuzz -seeds DIR` writes codings of a few generated leaves.

#include <fv/format/LeafMeshCoding.h>
#include <fv/format/PayloadCodec.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace {

struct Counts {
  std::uint32_t vertices, indices, levelIndices;
  std::uint16_t flags, triangles;
};
static_assert(sizeof(Counts) == 16);

fv::NodeRecord recordOf(const Counts& c) {
  fv::NodeRecord r{};
  r.flags = static_cast<std::uint16_t>(fv::kNodeLeaf | fv::kNodeZstd | fv::kNodeMeshCoded |
                                       (c.flags & (fv::kNodeStrip | fv::kNodeIndex32)));
  r.vertexCount = c.vertices % 70000;  // past 65535: 32-bit indices
  r.indexCount = c.indices % 200000;
  r.lodIndexCount[0] = c.levelIndices % 100000;
  r.lodError[0] = r.lodIndexCount[0] ? 1.0f : 0.0f;
  r.count[3] = c.triangles;
  return r;
}

// Codings of a few grid leaves, each behind its counts: a start for the fuzzer.
void writeSeeds(const std::string& dir) {
  int k = 0;
  for (const std::uint32_t n : {3u, 12u, 40u})
    for (const bool strip : {false, true}) {
      fv::LeafData l;
      for (std::uint32_t y = 0; y < n; ++y)
        for (std::uint32_t x = 0; x < n; ++x) {
          l.positions.push_back(std::uint64_t{x * 5} | (std::uint64_t{y * 7} << 21) | (std::uint64_t{x + y} << 42));
          l.normals.push_back(0x7F000000u | (x << 8) | y);
          l.colors.push_back(0xFF000000u | (x << 16) | (y << 8));
        }
      for (std::uint32_t y = 0; y + 1 < n; ++y) {
        if (strip) {  // a row as one strip, a restart between rows
          for (std::uint32_t x = 0; x < n; ++x) l.indices.insert(l.indices.end(), {y * n + x, (y + 1) * n + x});
          l.indices.push_back(fv::kStripRestart32);
          l.triangles += 2 * (n - 1);
          continue;
        }
        for (std::uint32_t x = 0; x + 1 < n; ++x) {
          const std::uint32_t a = y * n + x;
          l.indices.insert(l.indices.end(), {a, a + 1, a + n + 1, a, a + n + 1, a + n});
          l.triangles += 2;
        }
      }
      if (strip) {
        l.indices.pop_back();
        l.strip = true;
      }
      l.lodIndices = {0, 1, n, 0, n, 1};
      fv::rotateTrianglesAsCoded(l.lodIndices);
      if (!strip) fv::rotateTrianglesAsCoded(l.indices);
      l.lodIndexCount[0] = 6;
      l.lodError[0] = 1.0f;
      std::uint16_t flags = 0;
      const std::vector<std::uint8_t> raw = fv::encodeLeaf(l, &flags);
      fv::NodeRecord r{};
      fv::setLeafCounts(r, l, flags);
      const std::vector<std::uint8_t> coded = fv::codeLeafMesh(r, raw);
      if (coded.empty()) continue;
      const Counts c{r.vertexCount, r.indexCount, 6, flags, static_cast<std::uint16_t>(l.triangles)};
      std::ofstream f(dir + "/seed-" + std::to_string(k++), std::ios::binary);
      f.write(reinterpret_cast<const char*>(&c), sizeof c);
      f.write(reinterpret_cast<const char*>(coded.data()), static_cast<std::streamsize>(coded.size()));
    }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  for (int i = 1; i + 1 < *argc; ++i)
    if (std::string((*argv)[i]) == "-seeds") {
      writeSeeds((*argv)[i + 1]);
      std::exit(0);
    }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < sizeof(Counts)) return 0;
  Counts c;
  std::memcpy(&c, data, sizeof c);
  const fv::NodeRecord r = recordOf(c);
  const std::uint64_t rawSize = fv::rawPayloadBytes(r);
  if (rawSize == 0) return 0;
  std::vector<std::uint8_t> raw(rawSize, 0);
  if (fv::decodeLeafMesh(r, data + sizeof c, size - sizeof c, raw.data()).empty())
    (void)fv::validateLeafPayload(r, raw.data(), raw.size(), nullptr);
  return 0;
}
