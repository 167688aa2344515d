#pragma once
// Streaming STL reader, binary and ASCII, for models too large for Assimp (which
// holds the whole file, about 340 bytes a triangle: a 100M-triangle scan's 5 GB
// binary STL would want 34 GB). Nothing but the read buffer is held.
//
// Which kind a file is: binary when its size is exactly the 84-byte header plus 50
// bytes for each triangle the header counts (whatever the header's text: SolidWorks
// and others begin binary headers with "solid"); else ASCII when it begins with
// "solid" and its first bytes are text; else binary, whose count must fit the file.
//
// Binary facet colours, in the attribute word's 15 bits: VisCAM / SolidView's (bit
// 15 set: the facet's own, red in the high bits) or, when the header holds
// "COLOR=r g b a" (four bytes), Materialise Magics' (bit 15 clear: the facet's own,
// red in the low bits; set: the header's). A facet without one is the default grey.
// ASCII keywords are case-blind; several solids in one file are read in turn; a loop
// of more than three vertices is fanned.
//
// Normals: the file's facet normal for the facet's three corners (STL has no shared
// vertices, so its models are flat-shaded, as the file says), where it agrees with
// the facet's winding; a zero, non-finite or opposed one is the winding's.
//
// Malformed input throws fv::Error naming the file and its line (ASCII) or byte
// (binary): a file too short for the triangles its header counts, a header count of
// 0 (with triangles after it or not), a bad number, a keyword out of place, an ASCII
// file that ends inside a facet, or one with no facet at all.

#include <fv/stage/TriangleSink.h>

#include <cstddef>
#include <filesystem>
#include <string>

namespace fv {

void readStl(const std::filesystem::path& path, TriangleSink& sink);
// The same on a memory block (fuzzing, tests); `name` appears in errors.
void readStlMemory(const void* data, std::size_t size, const std::string& name, TriangleSink& sink);

}  // namespace fv
