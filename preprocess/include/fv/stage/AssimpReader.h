#pragma once
// Models through Assimp: what fv-build's own readers hand on (glTF 1.0, and glTF
// requiring an extension GltfReader.h does not read, such as Draco compression),
// and any format from memory for the fuzzer; the tests compare the own readers
// with it. Node transforms are applied (normals by the inverse transpose, winding
// kept on mirrored nodes), base colours and vertex colours become vertex RGBA.
// Assimp holds the whole file in memory, about 340 bytes a triangle.

#include <fv/stage/TriangleSink.h>

#include <cstddef>
#include <filesystem>
#include <string>

namespace fv {

void readWithAssimp(const std::filesystem::path& path, TriangleSink& sink);
// The same from memory; `formatHint` is the extension without the dot ("obj").
void readWithAssimpMemory(const void* data, std::size_t size, const std::string& formatHint,
                          const std::string& name, TriangleSink& sink);

}  // namespace fv
