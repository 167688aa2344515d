#pragma once
// OFF and glTF 2.0 (.gltf/.glb) through Assimp (and OBJ or STL from memory, for the
// fuzzer: fv-build reads those with ObjReader.h and StlReader.h): node transforms are
// applied (normals by the inverse transpose, winding kept on mirrored nodes), base
// colours and vertex colours become vertex RGBA. Assimp holds the whole file in
// memory, so for models beyond a few million triangles PLY, OBJ or STL is the format.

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
