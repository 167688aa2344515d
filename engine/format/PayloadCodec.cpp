#include <fv/format/PayloadCodec.h>

#include <fv/format/Checksum.h>

#include <cmath>
#include <cstring>

namespace fv {
namespace {

std::size_t align(std::size_t n, std::size_t a) { return (n + a - 1) / a * a; }

struct Writer {
  std::vector<std::uint8_t>& out;
  void put(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    out.insert(out.end(), b, b + n);
  }
  void pad(std::size_t a) { out.resize(align(out.size(), a), 0); }
};

// Offsets of the K1/K2 streams of one class starting at `at`; returns the end.
std::size_t classLayout(int cls, std::uint32_t n, std::size_t at, VoxelStreams* s) {
  s->count = n;
  s->positionsOffset = at;
  at = align(at + std::size_t(n) * 6, 4);
  const std::size_t per = cls == 2 ? 6 : 1;
  s->normalsOffset = at;
  at += std::size_t(n) * 4 * per;
  s->frontOffset = at;
  at += std::size_t(n) * 4 * per;
  if (cls != 2) {
    s->backOffset = at;
    at += std::size_t(n) * 4;
  }
  return at;
}

}  // namespace

LeafStreams leafStreams(std::uint32_t vertexCount, bool index32) {
  LeafStreams s;
  s.positions = sizeof(LeafPayloadHeader);
  s.normals = s.positions + std::size_t(vertexCount) * 8;
  s.colors = s.normals + std::size_t(vertexCount) * 4;
  s.indices = s.colors + std::size_t(vertexCount) * 4;
  s.indexBytes = index32 ? 4 : 2;
  return s;
}

std::size_t leafPayloadBytes(std::uint32_t v, std::uint32_t i, bool index32) {
  const LeafStreams s = leafStreams(v, index32);
  return align(s.indices + std::size_t(i) * s.indexBytes, kPayloadAlignment);
}

std::size_t innerPayloadBytes(std::uint32_t k1a, std::uint32_t k1b, std::uint32_t k2) {
  VoxelStreams s;
  std::size_t at = sizeof(InnerPayloadHeader);
  at = classLayout(0, k1a, at, &s);
  at = classLayout(1, k1b, at, &s);
  at = classLayout(2, k2, at, &s);
  return align(at, kPayloadAlignment);
}

std::vector<std::uint8_t> encodeLeaf(const LeafData& leaf, std::uint16_t* flags) {
  const auto v = static_cast<std::uint32_t>(leaf.positions.size());
  const auto i = static_cast<std::uint32_t>(leaf.indices.size());
  const bool index32 = v > 65535;  // 16-bit ids 0..65534 leave 0xFFFF for restarts
  *flags = static_cast<std::uint16_t>(kNodeLeaf | (leaf.strip ? kNodeStrip : 0) | (index32 ? kNodeIndex32 : 0));
  std::vector<std::uint8_t> out;
  out.reserve(leafPayloadBytes(v, i + static_cast<std::uint32_t>(leaf.lodIndices.size()), index32));
  Writer w{out};
  const LeafPayloadHeader h{kLeafMagic, v, i, static_cast<std::uint32_t>(*flags & (kNodeStrip | kNodeIndex32))};
  w.put(&h, sizeof h);
  w.put(leaf.positions.data(), std::size_t(v) * 8);
  w.put(leaf.normals.data(), std::size_t(v) * 4);
  w.put(leaf.colors.data(), std::size_t(v) * 4);
  for (const std::vector<std::uint32_t>* list : {&leaf.indices, &leaf.lodIndices}) {
    if (index32) {
      w.put(list->data(), list->size() * 4);
    } else {
      for (std::uint32_t x : *list) {
        const auto s = static_cast<std::uint16_t>(x == kStripRestart32 ? kStripRestart16 : x);
        w.put(&s, 2);
      }
    }
  }
  w.pad(kPayloadAlignment);
  return out;
}

void setLeafCounts(NodeRecord& r, const LeafData& leaf, std::uint16_t flags) {
  r.flags = flags;
  r.vertexCount = static_cast<std::uint32_t>(leaf.positions.size());
  r.indexCount = static_cast<std::uint32_t>(leaf.indices.size());
  r.count[int(PrimClass::Triangle)] = leaf.triangles;
  for (int l = 0; l < kMaxLeafLods; ++l) {
    r.lodIndexCount[l] = leaf.lodIndexCount[l];
    r.lodError[l] = leaf.lodError[l];
  }
}

std::vector<std::uint8_t> encodeInner(const InnerData& inner) {
  std::vector<std::uint8_t> out;
  const auto na = static_cast<std::uint32_t>(inner.k1a.size()), nb = static_cast<std::uint32_t>(inner.k1b.size()),
             n2 = static_cast<std::uint32_t>(inner.k2.size());
  out.reserve(innerPayloadBytes(na, nb, n2));
  Writer w{out};
  const InnerPayloadHeader h{kInnerMagic, {na, nb, n2}};
  w.put(&h, sizeof h);
  for (const auto* k1 : {&inner.k1a, &inner.k1b}) {
    for (const auto& vx : *k1) w.put(vx.pos, 6);
    w.pad(4);
    for (const auto& vx : *k1) w.put(&vx.normal, 4);
    for (const auto& vx : *k1) w.put(&vx.front, 4);
    for (const auto& vx : *k1) w.put(&vx.back, 4);
  }
  for (const auto& vx : inner.k2) w.put(vx.pos, 6);
  w.pad(4);
  for (const auto& vx : inner.k2) w.put(vx.normal, 24);
  for (const auto& vx : inner.k2) w.put(vx.color, 24);
  w.pad(kPayloadAlignment);
  return out;
}

std::string validateLeafPayload(const NodeRecord& r, const std::uint8_t* bytes, std::size_t size, LeafView* out) {
  if (!(r.flags & kNodeLeaf)) return "not a leaf";
  const bool stored = !(r.flags & kNodeZstd);  // else unpacked, its stored bytes checked
  if (stored && size != r.payloadBytes) return "payload size " + std::to_string(size) + " != record " + std::to_string(r.payloadBytes);
  if (size < sizeof(LeafPayloadHeader)) return "payload shorter than its header";
  if (stored && crc32c(bytes, size) != r.payloadCrc) return "payload checksum mismatch";
  LeafPayloadHeader h;
  std::memcpy(&h, bytes, sizeof h);
  if (h.magic != kLeafMagic) return "bad leaf payload magic";
  if (h.vertexCount != r.vertexCount || h.indexCount != r.indexCount) return "leaf counts disagree with the record";
  if (h.flags != (r.flags & (kNodeStrip | kNodeIndex32))) return "leaf flags disagree with the record";
  const bool index32 = h.flags & kNodeIndex32, strip = h.flags & kNodeStrip;
  std::uint32_t lodCount = 0;
  for (int l = 0; l < kMaxLeafLods; ++l) {
    const std::uint32_t n = r.lodIndexCount[l];
    if (n == 0) break;
    if (n % 3 != 0) return "leaf level " + std::to_string(l + 1) + " index count not a multiple of 3";
    if (!std::isfinite(r.lodError[l]) || r.lodError[l] < 0.0f) return "leaf level " + std::to_string(l + 1) + " has a bad error";
    if (n / 3 > r.count[int(PrimClass::Triangle)]) return "leaf level " + std::to_string(l + 1) + " has more triangles than the leaf";
    ++lodCount;
  }
  const std::uint64_t lodIndices = leafLevelIndices(r);
  for (int l = static_cast<int>(lodCount); l < kMaxLeafLods; ++l)
    if (r.lodIndexCount[l] != 0 || r.lodError[l] != 0.0f) return "leaf level counts have a gap";
  if (lodIndices > 0xFFFFFFFFull - h.indexCount) return "leaf level counts overflow";
  if (size != leafPayloadBytes(h.vertexCount, h.indexCount + static_cast<std::uint32_t>(lodIndices), index32))
    return "leaf payload size does not match its counts";
  if (!strip && h.indexCount % 3 != 0) return "triangle list index count not a multiple of 3";
  LeafView v;
  v.vertexCount = h.vertexCount;
  v.indexCount = h.indexCount;
  v.strip = strip;
  v.index32 = index32;
  const LeafStreams streams = leafStreams(h.vertexCount, index32);
  v.positionsOffset = streams.positions;
  v.normalsOffset = streams.normals;
  v.colorsOffset = streams.colors;
  v.indicesOffset = streams.indices;
  v.positions = reinterpret_cast<const std::uint64_t*>(bytes + v.positionsOffset);
  v.normals = reinterpret_cast<const std::uint32_t*>(bytes + v.normalsOffset);
  v.colors = reinterpret_cast<const std::uint32_t*>(bytes + v.colorsOffset);
  v.indices = bytes + v.indicesOffset;
  // Every index must name a vertex (or be a strip restart): the GPU must never read
  // past a buffer because a file said so.
  // Also the levels', which are lists: no restarts.
  std::uint32_t triangles = 0, run = 0;
  const std::uint32_t total = h.indexCount + static_cast<std::uint32_t>(lodIndices);
  for (std::uint32_t k = 0; k < total; ++k) {
    const std::uint32_t x = v.index(k);
    if (strip && k < h.indexCount && x == kStripRestart32) {
      run = 0;
      continue;
    }
    if (x >= h.vertexCount) return "index " + std::to_string(k) + " names vertex " + std::to_string(x) + " of " +
                                   std::to_string(h.vertexCount);
    if (strip && k < h.indexCount && ++run >= 3) ++triangles;
  }
  if (!strip) triangles = h.indexCount / 3;
  if (triangles != r.count[int(PrimClass::Triangle)]) return "leaf triangle count disagrees with the record";
  v.lodCount = lodCount;
  for (std::uint32_t l = 0, at = h.indexCount; l < lodCount; at += r.lodIndexCount[l], ++l) {
    v.lodFirstIndex[l] = at;
    v.lodIndexCount[l] = r.lodIndexCount[l];
    v.lodError[l] = r.lodError[l];
  }
  if (out) *out = v;
  return {};
}

std::string validateInnerPayload(const NodeRecord& r, const std::uint8_t* bytes, std::size_t size, InnerView* out) {
  if (r.flags & kNodeLeaf) return "not an inner node";
  const bool stored = !(r.flags & kNodeZstd);  // else unpacked, its stored bytes checked
  if (stored && size != r.payloadBytes) return "payload size " + std::to_string(size) + " != record " + std::to_string(r.payloadBytes);
  if (size < sizeof(InnerPayloadHeader)) return "payload shorter than its header";
  if (stored && crc32c(bytes, size) != r.payloadCrc) return "payload checksum mismatch";
  InnerPayloadHeader h;
  std::memcpy(&h, bytes, sizeof h);
  if (h.magic != kInnerMagic) return "bad inner payload magic";
  for (int c = 0; c < 3; ++c)
    if (h.count[c] != r.count[c]) return "voxel counts disagree with the record";
  if (size != innerPayloadBytes(h.count[0], h.count[1], h.count[2])) return "inner payload size does not match its counts";
  InnerView v;
  std::size_t at = sizeof(InnerPayloadHeader);
  for (int c = 0; c < 3; ++c) at = classLayout(c, h.count[c], at, &v.cls[c]);
  if (out) *out = v;
  return {};
}

std::uint64_t rawPayloadBytes(const NodeRecord& r) {
  if (!(r.flags & kNodeLeaf)) return innerPayloadBytes(r.count[0], r.count[1], r.count[2]);
  const std::uint64_t indices = r.indexCount + leafLevelIndices(r);
  if (indices > 0xFFFFFFFFull) return 0;
  return leafPayloadBytes(r.vertexCount, static_cast<std::uint32_t>(indices), r.flags & kNodeIndex32);
}

std::string validatePayload(const NodeRecord& r, const std::uint8_t* bytes, std::size_t size) {
  return (r.flags & kNodeLeaf) ? validateLeafPayload(r, bytes, size, nullptr)
                               : validateInnerPayload(r, bytes, size, nullptr);
}

}  // namespace fv
