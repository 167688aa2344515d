#pragma once
// CRC-32C (Castagnoli), the checksum of every on-disk record and payload. Slice-by-8
// software implementation: ~1–2 GB/s, far above what the disk delivers.

#include <cstddef>
#include <cstdint>

namespace fv {

// Continues a running CRC: crc32c(b, crc32c(a)) == crc32c(a ++ b). Start with 0.
std::uint32_t crc32c(const void* data, std::size_t bytes, std::uint32_t crc = 0);

}  // namespace fv
