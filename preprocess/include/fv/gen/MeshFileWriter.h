#pragma once
// A model file a generator's mesh is written to (PLY, OBJ, STL or GLB), assembled so that
// an interrupted run leaves nothing at the output path (fv/core/AtomicFile.h).

#include <fv/gen/MeshBuilder.h>

#include <filesystem>
#include <memory>
#include <string>

namespace fv {

struct MeshFileOptions {
  glm::dvec3 offset{0.0};        // added to every position
  bool doublePositions = false;  // PLY: "property double x", which keeps precision at large offsets
  std::string comment;           // one comment line (e.g. the generator command)
};

class MeshFileWriter : public MeshBuilder {
 public:
  std::uint64_t vertexCount() const final { return mVertices; }
  std::uint64_t faceCount() const final { return mFaces; }
  // Completes the file at its path; until then nothing is there.
  virtual void finish() = 0;

 protected:
  std::uint64_t mVertices = 0;  // counted by the writers as they write
  std::uint64_t mFaces = 0;
};

// By the path's extension, in any case: .ply (binary little-endian), .obj, .stl
// (binary), .glb. Throws fv::Error naming the path for any other, and for a non-zero
// offset in STL, whose float positions would lose the model to it.
std::unique_ptr<MeshFileWriter> makeMeshFileWriter(const std::filesystem::path& path, const MeshFileOptions& options);

}  // namespace fv
