#include <fv/format/PayloadCompression.h>

#include <fv/format/Checksum.h>
#include <fv/format/PayloadCodec.h>

#include <zstd.h>

#include <algorithm>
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

}  // namespace

std::vector<std::uint8_t> compressPayload(const std::vector<std::uint8_t>& raw, int level) {
  std::vector<std::uint8_t> out(ZSTD_compressBound(raw.size()) + kPayloadAlignment);
  ZSTD_CCtx* c = compressionContext();
  if (!c) return {};
  // One shot: the frame records the content size, which unpackPayload checks.
  const std::size_t n = ZSTD_compressCCtx(c, out.data(), out.size(), raw.data(), raw.size(), level);
  if (ZSTD_isError(n)) return {};
  const std::size_t padded = (n + kPayloadAlignment - 1) / kPayloadAlignment * kPayloadAlignment;
  if (padded >= raw.size() || raw.size() > kMaxCompressionRatio * padded) return {};
  std::fill(out.begin() + static_cast<std::ptrdiff_t>(n), out.begin() + static_cast<std::ptrdiff_t>(padded), 0);
  out.resize(padded);
  return out;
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
  if (content != raw)
    return "compressed payload holds " +
           (content == ZSTD_CONTENTSIZE_UNKNOWN || content == ZSTD_CONTENTSIZE_ERROR ? std::string("an unknown size")
                                                                                     : std::to_string(content) + " bytes") +
           ", the record's counts " + std::to_string(raw);
  ZSTD_DCtx* d = decompressionContext();
  if (!d) return "no memory to decompress a payload";
  std::vector<std::uint8_t> out(raw);
  const std::size_t n = ZSTD_decompressDCtx(d, out.data(), out.size(), bytes.data(), frame);
  if (ZSTD_isError(n)) return std::string("compressed payload does not decompress (") + ZSTD_getErrorName(n) + ")";
  if (n != raw) return "compressed payload decompresses to " + std::to_string(n) + " bytes, not " + std::to_string(raw);
  bytes.swap(out);
  return {};
}

}  // namespace fv
