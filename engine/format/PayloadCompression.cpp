#include <fv/format/PayloadCompression.h>

#include <fv/format/Checksum.h>
#include <fv/format/LeafMeshCoding.h>
#include <fv/format/PayloadCodec.h>

#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <string>

namespace fv {
namespace {

// One context per thread, kept: making one costs more than a small payload's work.
struct ContextDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
  void operator()(ZSTD_DCtx* c) const { ZSTD_freeDCtx(c); }
};

ZSTD_CCtx* compressionContext() {
  thread_local std::unique_ptr<ZSTD_CCtx, ContextDeleter> c(ZSTD_createCCtx());
  return c.get();
}

ZSTD_DCtx* decompressionContext() {
  thread_local std::unique_ptr<ZSTD_DCtx, ContextDeleter> c(ZSTD_createDCtx());
  return c.get();
}

// A leaf payload's streams after its header: `vertices` positions of 8 bytes,
// normals and colours of 4, then indices of `indexBytes` to the end (with the
// padding, a multiple of 8 like all before it). Each is turned into byte planes
// (`toPlanes`) or back.
void transposeLeafStreams(const std::uint8_t* src, std::uint8_t* dst, std::size_t size, std::uint64_t vertices,
                          int indexBytes, bool toPlanes) {
  std::memcpy(dst, src, sizeof(LeafPayloadHeader));
  std::size_t at = sizeof(LeafPayloadHeader);
  const auto stream = [&](std::size_t count, int width) {
    for (std::size_t i = 0; i < count; ++i)
      for (int k = 0; k < width; ++k) {
        const std::size_t element = at + i * width + k, plane = at + k * count + i;
        if (toPlanes) dst[plane] = src[element];
        else dst[element] = src[plane];
      }
    at += count * width;
  };
  stream(vertices, 8);
  stream(vertices, 4);
  stream(vertices, 4);
  stream((size - at) / indexBytes, indexBytes);
}

// Whether `raw` is a leaf payload whose streams can be laid out as planes: its own
// header's counts, and the rest a whole number of indices.
bool planable(const std::vector<std::uint8_t>& raw, std::uint64_t* vertices, int* indexBytes) {
  if (raw.size() < sizeof(LeafPayloadHeader)) return false;
  LeafPayloadHeader h;
  std::memcpy(&h, raw.data(), sizeof h);
  if (h.magic != kLeafMagic) return false;
  *vertices = h.vertexCount;
  *indexBytes = (h.flags & kNodeIndex32) ? 4 : 2;
  const std::uint64_t streams = sizeof h + 16ull * h.vertexCount;
  return streams <= raw.size() && (raw.size() - streams) % static_cast<std::uint64_t>(*indexBytes) == 0;
}

}  // namespace

std::vector<std::uint8_t> compressPayload(const NodeRecord& r, const std::vector<std::uint8_t>& raw, int level,
                                          std::uint16_t* flags) {
  *flags = 0;
  ZSTD_CCtx* c = compressionContext();
  if (!c) return {};
  // One shot: the frame records the content size, which unpackPayload checks.
  const auto frame = [&](const std::vector<std::uint8_t>& in) {
    std::vector<std::uint8_t> out(ZSTD_compressBound(in.size()) + kPayloadAlignment);
    const std::size_t n = ZSTD_compressCCtx(c, out.data(), out.size(), in.data(), in.size(), level);
    if (ZSTD_isError(n)) return std::vector<std::uint8_t>();
    out.resize(n);
    return out;
  };
  std::vector<std::uint8_t> best;
  std::uint16_t how = kNodeZstd;
  // Kept only if smaller than the best so far and within what readers accept: smaller
  // than raw once padded, and not by more than kMaxCompressionRatio (a flat, regular
  // grid of a leaf codes 2,500 times smaller; as byte planes it stays within it).
  const auto keepIfSmaller = [&](std::vector<std::uint8_t> z, std::uint16_t f) {
    const std::size_t padded = (z.size() + kPayloadAlignment - 1) / kPayloadAlignment * kPayloadAlignment;
    if (z.empty() || padded >= raw.size() || raw.size() > kMaxCompressionRatio * padded) return;
    if (best.empty() || padded < best.size()) {
      best = std::move(z);
      best.resize(padded, 0);
      how = f;
    }
  };
  // A leaf coded by meshoptimizer's codecs wherever it codes: tried three ways, coded
  // was the smallest for every leaf of the 10M models (a third smaller than byte
  // planes on the scan and the isosurface, a sixth on the assembly). A leaf that
  // does not code (or codes too small) both as byte planes (a fifth smaller than as
  // laid out on scans) and as laid out (a CAD model's clipped leaves, now and then),
  // the smaller kept.
  if (r.flags & kNodeLeaf) {
    if (const std::vector<std::uint8_t> coded = codeLeafMesh(r, raw); !coded.empty())
      keepIfSmaller(frame(coded), kNodeZstd | kNodeMeshCoded);
  }
  if (best.empty()) {
    keepIfSmaller(frame(raw), kNodeZstd);
    std::uint64_t vertices = 0;
    int indexBytes = 2;
    if ((r.flags & kNodeLeaf) && planable(raw, &vertices, &indexBytes)) {
      std::vector<std::uint8_t> planed(raw.size());
      transposeLeafStreams(raw.data(), planed.data(), raw.size(), vertices, indexBytes, true);
      keepIfSmaller(frame(planed), kNodeZstd | kNodePlanes);
    }
  }
  if (best.empty()) return {};
  *flags = how;
  return best;
}

std::string unpackPayload(const NodeRecord& r, std::vector<std::uint8_t>& bytes) {
  if (!(r.flags & kNodeZstd)) return {};
  if (bytes.size() != r.payloadBytes)
    return "payload size " + std::to_string(bytes.size()) + " != record " + std::to_string(r.payloadBytes);
  if (crc32c(bytes.data(), bytes.size()) != r.payloadCrc) return "payload checksum mismatch";
  const std::uint64_t raw = rawPayloadBytes(r);
  if (raw == 0 || raw > kMaxCompressionRatio * bytes.size())
    return "compressed payload of " + std::to_string(bytes.size()) + " bytes for a record of " + std::to_string(raw);
  const std::size_t frame = ZSTD_findFrameCompressedSize(bytes.data(), bytes.size());
  if (ZSTD_isError(frame)) return std::string("compressed payload is not a zstd frame (") + ZSTD_getErrorName(frame) + ")";
  if (bytes.size() - frame >= kPayloadAlignment ||
      std::any_of(bytes.begin() + static_cast<std::ptrdiff_t>(frame), bytes.end(), [](std::uint8_t b) { return b != 0; }))
    return "bytes after the compressed payload's frame";
  const unsigned long long content = ZSTD_getFrameContentSize(bytes.data(), frame);
  // A coded leaf's frame holds its coding, never more than the raw size
  // (codeLeafMesh); any other the raw payload itself.
  const bool coded = r.flags & kNodeMeshCoded;
  const bool known = content != ZSTD_CONTENTSIZE_UNKNOWN && content != ZSTD_CONTENTSIZE_ERROR;
  if (!known || (coded ? content > raw : content != raw))
    return "compressed payload holds " + (known ? std::to_string(content) + " bytes" : std::string("an unknown size")) +
           ", the record's counts " + (coded ? "at most " : "") + std::to_string(raw);
  ZSTD_DCtx* d = decompressionContext();
  if (!d) return "no memory to decompress a payload";
  // A coded leaf decompresses into this worker's scratch, kept, and decodes from there.
  thread_local std::vector<std::uint8_t> scratch;
  std::vector<std::uint8_t> out;
  std::vector<std::uint8_t>& into = coded ? scratch : out;
  into.resize(content);
  const std::size_t n = ZSTD_decompressDCtx(d, into.data(), into.size(), bytes.data(), frame);
  if (ZSTD_isError(n)) return std::string("compressed payload does not decompress (") + ZSTD_getErrorName(n) + ")";
  if (n != content) return "compressed payload decompresses to " + std::to_string(n) + " bytes, not " + std::to_string(content);
  if (coded) {
    bytes.assign(raw, 0);
    return decodeLeafMesh(r, scratch.data(), n, bytes.data());
  }
  if (r.flags & kNodePlanes) {
    // The counts were checked against the raw size above (rawPayloadBytes): the
    // streams fit.
    bytes.resize(raw);
    transposeLeafStreams(out.data(), bytes.data(), out.size(), r.vertexCount, (r.flags & kNodeIndex32) ? 4 : 2, false);
    return {};
  }
  bytes.swap(out);
  return {};
}

}  // namespace fv
