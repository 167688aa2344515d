#pragma once
// Payloads compressed as stored (kNodeZstd, format version 3): the payload as
// PayloadCodec.h lays it out, as one zstd frame, zero-padded to a multiple of 8 so
// that payloads stay back to back and aligned in tree-K.dat; a leaf's streams may
// be laid out as byte planes first (kNodePlanes: the first bytes of every position,
// then the second bytes, and so on) or coded by meshoptimizer's codecs
// (kNodeMeshCoded, format version 4), where that compresses smaller. Forests shrink by
// a third or more (grid positions, octahedral normals, slowly varying colours), that
// much less to read from disk or a server and to hold in a page cache; the I/O
// workers decompress at several hundred MB/s a core, off the render thread. The RAM
// and GPU caches hold payloads raw.

#include <fv/format/ForestFormat.h>

#include <cstdint>
#include <string>
#include <vector>

namespace fv {

// No record may claim more raw bytes than this many times its stored ones (a forged
// count must not make a reader allocate gigabytes for a few bytes of frame). fv-build's
// payloads compress by 1.3-2 (a flat plane's voxel nodes by 3.7); one that would
// compress by more is stored raw.
inline constexpr std::uint64_t kMaxCompressionRatio = 32;

// `raw`, the payload of record `r` (its counts and flags), as a zstd frame at `level`
// (1 to 19), zero-padded to a multiple of 8; empty when that would not be smaller
// than `raw`, or smaller by more than kMaxCompressionRatio (the payload is then
// stored raw). A leaf is coded first (kNodeMeshCoded, LeafMeshCoding.h); one that
// does not code, or codes past that bound, is compressed as byte planes
// (kNodePlanes) and as laid out, the smaller kept. `flags` gets the record's flags
// for what was done (kNodeZstd and those).
std::vector<std::uint8_t> compressPayload(const NodeRecord& r, const std::vector<std::uint8_t>& raw, int level,
                                          std::uint16_t* flags);

// A payload as read (the record's payloadBytes) made the raw payload: a compressed
// record's stored size, CRC and frame are checked and the frame decompressed in
// place; a raw record's bytes are left as they are (PayloadCodec.h's validate*
// check those). "" or what is wrong.
std::string unpackPayload(const NodeRecord& r, std::vector<std::uint8_t>& bytes);

}  // namespace fv
