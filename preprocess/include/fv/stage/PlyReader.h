#pragma once
// Streaming PLY reader (ASCII, binary little and big endian) written for scale:
// any vertex property order, float or double positions, uchar/ushort/float colours,
// optional normals (computed, area-weighted, when absent), faces as lists of any
// size (fan-triangulated) and Stanford "tristrips". The vertex table is the only
// thing held, in a MappedArray that spills to a trimmed temporary file when large.
//
// Malformed input throws fv::Error naming the file and the byte offset (binary) or
// line (ASCII): truncated data, counts the file cannot hold, indices out of range,
// unknown types, trailing garbage after the last element.

#include <fv/stage/TriangleSink.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace fv {

struct PlyReadOptions {
  std::filesystem::path tempDir;                 // where a large vertex table spills
  std::uint64_t spillBytes = 256ull << 20;       // tables of this size or more spill
  std::uint64_t facesPerTrim = 1ull << 22;       // faces between RSS trims of the table
  std::uint32_t maxFaceVertices = 1u << 16;      // a longer polygon is treated as corrupt
};

void readPly(const std::filesystem::path& path, TriangleSink& sink, const PlyReadOptions& options = {});
// The same on a memory block (fuzzing, tests); `name` appears in errors.
void readPlyMemory(const void* data, std::size_t size, const std::string& name, TriangleSink& sink,
                   const PlyReadOptions& options = {});

}  // namespace fv
