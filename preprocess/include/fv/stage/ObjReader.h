#pragma once
// Streaming Wavefront OBJ reader, for models too large for Assimp (which holds the
// whole file, about 340 bytes a triangle: a 100M-triangle scan would not fit in
// 24 GB). Reads `v` (with optional r g b), `vn`, `f` with any of v, v/vt, v//vn,
// v/vt/vn and negative (relative) indices, polygons fan-triangulated, `mtllib` and
// `usemtl` for Kd colours (times a vertex colour). Only the vertex and normal tables
// are held, in MappedArrays that spill to a trimmed temporary file when large.
//
// Faces without normals get CreaseNormals.h's: the average of the faces sharing the
// vertex that meet at under 60 degrees. That takes a second pass over the file, for
// those faces only.
//
// Malformed input throws fv::Error naming the file and line: a bad number, an index
// of 0 or past the vertices read so far, a line longer than 16 MB.

#include <fv/stage/TriangleSink.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace fv {

struct ObjReadOptions {
  std::filesystem::path tempDir;            // where large tables spill
  std::uint64_t spillBytes = 256ull << 20;  // tables of this size or more spill
  std::uint64_t facesPerTrim = 1ull << 22;  // faces between RSS trims of the tables
};

void readObj(const std::filesystem::path& path, TriangleSink& sink, const ObjReadOptions& options = {});
// The same on a memory block (fuzzing, tests); `name` appears in errors; `mtllib`
// files are looked for in `materialDir` (none when empty).
void readObjMemory(const void* data, std::size_t size, const std::string& name, TriangleSink& sink,
                   const ObjReadOptions& options = {}, const std::filesystem::path& materialDir = {});

}  // namespace fv
