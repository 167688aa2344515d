#include <fv/format/LeafMeshCoding.h>

#include <fv/format/LeafGrid.h>
#include <fv/format/PayloadCodec.h>

#include <meshoptimizer.h>

#include <algorithm>
#include <cstring>
#include <mutex>

namespace fv {
namespace {

struct CodedLeafHeader {
  LeafPayloadHeader leaf;
  std::uint32_t origin[3];  // smallest grid coordinate of the leaf's vertices per axis
  std::uint32_t bytes[5];   // positions, normals, colours, the leaf's indices, its levels'
};
static_assert(sizeof(CodedLeafHeader) == 48);

enum Stream { kPositions, kNormals, kColors, kIndices, kLevelIndices };

// The encoders' formats pinned rather than left to the library's defaults: a forest's
// triangles were turned by the index codec of one version (rotateTrianglesAsCoded),
// and a later library must code them the same way for the round trip to hold.
void pinCodecVersions() {
  static std::once_flag once;
  std::call_once(once, [] {
    meshopt_encodeIndexVersion(1);
    meshopt_encodeVertexVersion(0);
  });
}

// A leaf's streams in its raw payload (leafStreams), with the counts its record gives.
struct RawLayout : LeafStreams {
  std::uint32_t vertices = 0;
  std::uint64_t ownIndices = 0, levelIndices = 0;
  explicit RawLayout(const NodeRecord& r)
      : LeafStreams(leafStreams(r.vertexCount, r.flags & kNodeIndex32)),
        vertices(r.vertexCount),
        ownIndices(r.indexCount),
        levelIndices(leafLevelIndices(r)) {}
};

void append(std::vector<std::uint8_t>& out, const std::vector<std::uint8_t>& part) {
  out.insert(out.end(), part.begin(), part.end());
}

std::vector<std::uint8_t> codeVertices(const void* vertices, std::size_t count, std::size_t size) {
  std::vector<std::uint8_t> out(meshopt_encodeVertexBufferBound(count, size));
  out.resize(meshopt_encodeVertexBuffer(out.data(), out.size(), vertices, count, size));
  return out;
}

std::vector<std::uint8_t> codeIndices(const std::vector<std::uint32_t>& indices, std::size_t vertices, bool sequence) {
  std::vector<std::uint8_t> out(sequence ? meshopt_encodeIndexSequenceBound(indices.size(), vertices)
                                         : meshopt_encodeIndexBufferBound(indices.size(), vertices));
  out.resize(sequence ? meshopt_encodeIndexSequence(out.data(), out.size(), indices.data(), indices.size())
                      : meshopt_encodeIndexBuffer(out.data(), out.size(), indices.data(), indices.size()));
  return out;
}

// `count` indices of `width` bytes from `p`, widened (a 16-bit strip's restarts stay 0xFFFF).
std::vector<std::uint32_t> readIndices(const std::uint8_t* p, std::uint64_t count, std::size_t width) {
  std::vector<std::uint32_t> out(count);
  for (std::uint64_t k = 0; k < count; ++k) {
    if (width == 4) {
      std::memcpy(&out[k], p + k * 4, 4);
    } else {
      std::uint16_t s;
      std::memcpy(&s, p + k * 2, 2);
      out[k] = s;
    }
  }
  return out;
}

void writeIndices(const std::vector<std::uint32_t>& indices, std::uint8_t* p, std::size_t width) {
  for (std::size_t k = 0; k < indices.size(); ++k) {
    if (width == 4) {
      std::memcpy(p + k * 4, &indices[k], 4);
    } else {
      const auto s = static_cast<std::uint16_t>(indices[k]);
      std::memcpy(p + k * 2, &s, 2);
    }
  }
}

}  // namespace

void rotateTrianglesAsCoded(std::vector<std::uint32_t>& list) {
  if (list.empty() || list.size() % 3 != 0) return;
  pinCodecVersions();
  const std::size_t vertices = std::size_t(*std::max_element(list.begin(), list.end())) + 1;
  const std::vector<std::uint8_t> coded = codeIndices(list, vertices, false);
  if (coded.empty()) return;
  std::vector<std::uint32_t> back(list.size());
  if (meshopt_decodeIndexBuffer(back.data(), back.size(), 4, coded.data(), coded.size()) == 0) list.swap(back);
}

void rotateLeafPayloadAsCoded(const NodeRecord& r, std::vector<std::uint8_t>& raw) {
  if (!(r.flags & kNodeLeaf) || raw.size() != rawPayloadBytes(r)) return;
  const RawLayout L(r);
  const auto turn = [&](std::size_t at, std::uint64_t count) {
    std::vector<std::uint32_t> list = readIndices(raw.data() + at, count, L.indexBytes);
    rotateTrianglesAsCoded(list);
    writeIndices(list, raw.data() + at, L.indexBytes);
  };
  if (!(r.flags & kNodeStrip)) turn(L.indices, L.ownIndices);
  turn(L.indices + L.ownIndices * L.indexBytes, L.levelIndices);
}

std::vector<std::uint8_t> codeLeafMesh(const NodeRecord& r, const std::vector<std::uint8_t>& raw) {
  if (!(r.flags & kNodeLeaf) || r.vertexCount == 0) return {};
  const std::uint64_t rawSize = rawPayloadBytes(r);
  if (rawSize == 0 || raw.size() != rawSize) return {};
  LeafPayloadHeader h;
  std::memcpy(&h, raw.data(), sizeof h);
  if (h.magic != kLeafMagic || h.vertexCount != r.vertexCount || h.indexCount != r.indexCount ||
      h.flags != (r.flags & (kNodeStrip | kNodeIndex32)))
    return {};
  const bool strip = r.flags & kNodeStrip;
  const RawLayout L(r);
  if ((!strip && L.ownIndices % 3 != 0) || L.levelIndices % 3 != 0) return {};
  pinCodecVersions();

  CodedLeafHeader c{};
  c.leaf = h;
  std::vector<std::uint32_t> xyz(std::size_t(L.vertices) * 3);
  for (int a = 0; a < 3; ++a) c.origin[a] = kLeafGridMax;
  for (std::uint32_t v = 0; v < L.vertices; ++v) {
    std::uint64_t p;
    std::memcpy(&p, raw.data() + L.positions + std::size_t(v) * 8, 8);
    const glm::uvec3 g = unpackLeafGrid(p);
    for (int a = 0; a < 3; ++a) {
      xyz[std::size_t(v) * 3 + a] = g[a];
      c.origin[a] = std::min(c.origin[a], g[a]);
    }
  }
  for (std::size_t k = 0; k < xyz.size(); ++k) xyz[k] -= c.origin[k % 3];

  const std::vector<std::uint8_t> parts[5] = {
      codeVertices(xyz.data(), L.vertices, 12),
      codeVertices(raw.data() + L.normals, L.vertices, 4),
      codeVertices(raw.data() + L.colors, L.vertices, 4),
      codeIndices(readIndices(raw.data() + L.indices, L.ownIndices, L.indexBytes), L.vertices, strip),
      L.levelIndices ? codeIndices(readIndices(raw.data() + L.indices + L.ownIndices * L.indexBytes, L.levelIndices, L.indexBytes),
                                   L.vertices, false)
                     : std::vector<std::uint8_t>(),
  };
  std::vector<std::uint8_t> out(sizeof c);
  for (int s = 0; s < 5; ++s) {
    if (parts[s].empty() && !(s == kLevelIndices && L.levelIndices == 0)) return {};
    c.bytes[s] = static_cast<std::uint32_t>(parts[s].size());
    append(out, parts[s]);
  }
  std::memcpy(out.data(), &c, sizeof c);
  if (out.size() > raw.size()) return {};
  // Kept only if it comes back byte for byte: a list the builder did not turn comes
  // back turned, a position with its top bit set without it.
  std::vector<std::uint8_t> back(raw.size(), 0);
  if (!decodeLeafMesh(r, out.data(), out.size(), back.data()).empty() || back != raw) return {};
  return out;
}

std::string decodeLeafMesh(const NodeRecord& r, const std::uint8_t* coded, std::size_t size, std::uint8_t* raw) {
  if (size < sizeof(CodedLeafHeader)) return "coded leaf shorter than its header";
  CodedLeafHeader c;
  std::memcpy(&c, coded, sizeof c);
  std::uint64_t total = sizeof c;
  for (std::uint32_t b : c.bytes) total += b;
  if (total != size) return "coded leaf's streams do not add up to its size";
  const RawLayout L(r);
  const bool strip = r.flags & kNodeStrip;
  if (L.vertices == 0) return "coded leaf without vertices";
  if ((!strip && L.ownIndices % 3 != 0) || L.levelIndices % 3 != 0) return "coded leaf's triangle lists are not whole triangles";
  if ((L.levelIndices == 0) != (c.bytes[kLevelIndices] == 0)) return "coded leaf's levels disagree with the record";
  // The header as coded: validateLeafPayload checks it against the record.
  std::memcpy(raw, &c.leaf, sizeof c.leaf);
  const std::uint8_t* at = coded + sizeof c;

  // Kept per I/O worker: decoding allocates nothing once warm.
  thread_local std::vector<std::uint32_t> xyz;
  xyz.resize(std::size_t(L.vertices) * 3);
  if (meshopt_decodeVertexBuffer(xyz.data(), L.vertices, 12, at, c.bytes[kPositions]) != 0)
    return "coded leaf's positions do not decode";
  for (std::uint32_t v = 0; v < L.vertices; ++v) {
    std::uint64_t g[3];
    for (int a = 0; a < 3; ++a) {
      g[a] = std::uint64_t(c.origin[a]) + xyz[std::size_t(v) * 3 + a];
      if (g[a] > kLeafGridMax) return "coded leaf's vertex " + std::to_string(v) + " lies off the leaf grid";
    }
    const std::uint64_t p = g[0] | (g[1] << 21) | (g[2] << 42);
    std::memcpy(raw + L.positions + std::size_t(v) * 8, &p, 8);
  }
  at += c.bytes[kPositions];
  if (meshopt_decodeVertexBuffer(raw + L.normals, L.vertices, 4, at, c.bytes[kNormals]) != 0)
    return "coded leaf's normals do not decode";
  at += c.bytes[kNormals];
  if (meshopt_decodeVertexBuffer(raw + L.colors, L.vertices, 4, at, c.bytes[kColors]) != 0)
    return "coded leaf's colours do not decode";
  at += c.bytes[kColors];
  std::uint8_t* indices = raw + L.indices;
  const int own = strip ? meshopt_decodeIndexSequence(indices, L.ownIndices, L.indexBytes, at, c.bytes[kIndices])
                        : meshopt_decodeIndexBuffer(indices, L.ownIndices, L.indexBytes, at, c.bytes[kIndices]);
  if (own != 0) return "coded leaf's indices do not decode";
  at += c.bytes[kIndices];
  if (L.levelIndices &&
      meshopt_decodeIndexBuffer(indices + L.ownIndices * L.indexBytes, L.levelIndices, L.indexBytes, at, c.bytes[kLevelIndices]) != 0)
    return "coded leaf's levels do not decode";
  return {};
}

}  // namespace fv
