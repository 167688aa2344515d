#include <fv/stage/InputFormat.h>

#include <fv/core/Error.h>
#include <fv/core/Text.h>
#include <fv/stage/GltfReader.h>
#include <fv/stage/ObjReader.h>
#include <fv/stage/OffReader.h>
#include <fv/stage/StlReader.h>

#include <algorithm>
#include <fstream>

namespace fv {

std::string detectInputFormat(const std::filesystem::path& path) {
  std::string ext = lowercaseExtension(path);
  if (!ext.empty()) ext.erase(0, 1);
  // A PLY file says so in its first line, whatever its name (a binary PLY named
  // .obj went to Assimp, which called it a bad OBJ). No other format starts so.
  // Only a regular file is looked into: opening a FIFO waits for a writer.
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) {
    std::ifstream f(path, std::ios::binary);
    char magic[4] = {};
    if (f) f.read(magic, 4);
    if (f && magic[0] == 'p' && magic[1] == 'l' && magic[2] == 'y' && (magic[3] == '\n' || magic[3] == '\r')) return "ply";
  }
  if (ext == "ply" || ext == "obj" || ext == "stl" || ext == "off" || ext == "gltf" || ext == "glb") return ext;
  if (!std::filesystem::exists(path, ec))
    throw errorInFile(path.string(), ec && ec != std::errc::no_such_file_or_directory ? "cannot open: " + ec.message()
                                                                                    : std::string("cannot open: no such file"));
  throw errorInFile(path.string(), "unsupported input format '" + path.extension().string() +
                                       "' (expected .ply, .obj, .stl, .off, .gltf or .glb)");
}

void stageInput(const std::filesystem::path& path, Stager& stager, const PlyReadOptions& plyOptions,
                const StlReadOptions& stlOptions) {
  const std::string format = detectInputFormat(path);
  stager.beginInput(path.string(), format);
  if (format == "ply") {
    readPly(path, stager, plyOptions);
  } else if (format == "obj") {
    // Our own streaming reader: Assimp holds a whole OBJ, about 340 bytes a triangle.
    ObjReadOptions o;
    o.tempDir = plyOptions.tempDir;
    o.spillBytes = plyOptions.spillBytes;
    o.facesPerTrim = plyOptions.facesPerTrim;
    readObj(path, stager, o);
  } else if (format == "stl") {
    readStl(path, stager, stlOptions);  // streaming too, for the same reason
  } else if (format == "off") {
    OffReadOptions o;  // streaming as well
    o.tempDir = plyOptions.tempDir;
    o.spillBytes = plyOptions.spillBytes;
    readOff(path, stager, o);
  } else {  // "gltf", "glb": buffers mapped, not held (glTF 1.0 goes on to Assimp)
    readGltf(path, stager);
  }
  stager.endInput();
}

}  // namespace fv
