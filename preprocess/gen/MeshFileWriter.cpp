#include <fv/gen/MeshFileWriter.h>

#include <fv/core/Error.h>
#include <fv/core/Text.h>
#include <fv/gen/GlbWriter.h>
#include <fv/gen/ObjWriter.h>
#include <fv/gen/PlyWriter.h>
#include <fv/gen/StlWriter.h>

namespace fv {

std::unique_ptr<MeshFileWriter> makeMeshFileWriter(const std::filesystem::path& path, const MeshFileOptions& options) {
  const std::string ext = lowercaseExtension(path);
  if (ext == ".ply") return std::make_unique<PlyWriter>(path, options);
  if (ext == ".obj") return std::make_unique<ObjWriter>(path, options);
  if (ext == ".stl") return std::make_unique<StlWriter>(path, options);
  if (ext == ".glb") return std::make_unique<GlbWriter>(path, options);
  throw errorInFile(path.string(), "unsupported output format '" + path.extension().string() +
                                       "' (PLY, OBJ, STL or glTF: name the output .ply, .obj, .stl or .glb)");
}

}  // namespace fv
