#pragma once
// Streaming OFF reader (Geomview's Object File Format, as CGAL, MeshLab and
// Princeton's shape benchmark write it), in place of Assimp, which held the whole
// file (about 340 bytes a triangle). Only the vertex table is held (32 bytes a
// vertex, and 64 more for the normals of a file that has none), in MappedArrays that
// spill to a trimmed temporary file when large.
//
// The header keyword [ST][C][N][4][n]OFF (optional, as Geomview has it; the counts
// may follow on its line), then the vertex, face and edge counts, the vertices (x y
// z, w with 4, Ndim coordinates with n, the first three kept; then a normal with N,
// a colour with C, texture coordinates with ST, skipped), then the faces: a corner
// count, the corners' indices and an optional colour. A colour is three or four
// numbers, bytes when one is over 1.5 (MeshLab writes them so), else from 0 to 1;
// a lone integer (a colour map's index) is ignored. A face's colour wins over its vertices'; without either,
// the default grey. Polygons are ear-clipped (PolygonTriangulator.h). Normals, when
// the file has none: CreaseNormals.h's by vertex index, which takes a second pass
// over the faces; a soup (four corners in five at a vertex no other face uses, as
// naive marching cubes writes them) is welded by position instead (WeldingSink.h),
// in two more passes. '#' starts a comment;
// blank lines are skipped; LF, CRLF or a CR alone ends a line; a UTF-8 byte order
// mark is skipped; a vertex count glued to the keyword ("OFF490 518 0", as in
// ModelNet) is read.
//
// Malformed input throws fv::Error naming the file and line: counts the file cannot
// hold (checked first: a vertex and a face take at least 2 bytes each), a bad number, a
// vertex with fewer values than its header asks, a face with fewer indices than it
// counts or an index past the vertices, a file that ends early, and binary OFF.

#include <fv/stage/TriangleSink.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace fv {

struct OffReadOptions {
  std::filesystem::path tempDir;            // where large tables spill
  std::uint64_t spillBytes = 256ull << 20;  // tables of this size or more spill
};

void readOff(const std::filesystem::path& path, TriangleSink& sink, const OffReadOptions& options = {});
// The same on a memory block (fuzzing, tests); `name` appears in errors.
void readOffMemory(const void* data, std::size_t size, const std::string& name, TriangleSink& sink,
                   const OffReadOptions& options = {});

}  // namespace fv
