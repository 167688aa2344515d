#pragma once
// Streaming STL reader, binary and ASCII, for models too large for Assimp (which
// holds the whole file, about 340 bytes a triangle: a 100M-triangle scan's 5 GB
// binary STL would want 34 GB). Nothing but the read buffer and, for smooth
// normals, a table of the distinct positions is held.
//
// Which kind a file is: binary when its size is exactly the 84-byte header plus 50
// bytes for each triangle the header counts (whatever the header's text: SolidWorks
// and others begin binary headers with "solid"); else ASCII when it begins with
// "solid" (after a UTF-8 byte order mark and blanks) and its first bytes after the
// first line are text (NULs and ^Zs may pad its end); else it is an error (any file
// of 84 bytes has some count, and only an exact size says binary, as for Assimp).
//
// Binary facet colours, in the attribute word's 15 bits: VisCAM / SolidView's (bit
// 15 set: the facet's own, red in the high bits) or, when the header holds
// "COLOR=r g b a" (four bytes), Materialise Magics' (bit 15 clear: the facet's own,
// red in the low bits; set: the header's; its alpha is not kept, as the renderer
// draws opaque). A facet without one is the default grey.
// ASCII keywords are case-blind; a solid's name runs to the end of its line (LF,
// CRLF or a lone CR), or in a file on one line to its first facet; several solids
// in one file are read in turn, and facets after an endsolid without a solid too;
// other words after an endsolid are skipped (Assimp did); a loop of more than three
// vertices is fanned; NaN may be spelt as MSVC prints it (1.#QNAN).
//
// Normals: STL shares no vertices, so by default the file is read twice, and the
// corners at one position are welded for their normals (WeldingSink.h: smooth within
// 60 degrees, a crease beyond), the file's own ignored. With facetNormals, once: the
// file's facet normal for the facet's three corners (flat-shaded, as the file says),
// where it is within 60 degrees of the facet's winding; a zero, non-finite or other
// one is the winding's.
//
// Malformed input throws fv::Error naming the file and its line (ASCII) or byte
// (binary): not an STL (neither kind, UTF-16 text), a size other than the binary
// header's count gives, a header count of 0, a bad number, a keyword out of place,
// an ASCII file that ends inside a facet, or one with no facet at all.

#include <fv/stage/TriangleSink.h>

#include <cstddef>
#include <filesystem>
#include <string>

namespace fv {

struct StlReadOptions {
  // Keep each facet's own normal and colour (one pass, nothing held but the read
  // buffer) instead of welding corners for smooth normals and near colours (two
  // passes, about 45-70 bytes per distinct position held: WeldingSink.h).
  bool facetNormals = false;
};

void readStl(const std::filesystem::path& path, TriangleSink& sink, const StlReadOptions& options = {});
// The same on a memory block (fuzzing, tests); `name` appears in errors.
void readStlMemory(const void* data, std::size_t size, const std::string& name, TriangleSink& sink,
                   const StlReadOptions& options = {});

}  // namespace fv
