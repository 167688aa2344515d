#pragma once
// Writes a MeshBuilder's output as binary little-endian PLY. Vertices and faces
// stream to two scratch files (the counts belong in the header, before the data),
// and the PLY is assembled atomically at finish(): an interrupted run leaves
// nothing at the output path.

#include <fv/core/TempFile.h>
#include <fv/gen/MeshBuilder.h>

#include <filesystem>

namespace fv {

struct PlyWriterOptions {
  glm::dvec3 offset{0.0};         // added to every position
  bool doublePositions = false;   // "property double x": keeps precision at large offsets
  std::string comment;            // one header comment line (e.g. the generator command)
};

class PlyWriter final : public MeshBuilder {
 public:
  PlyWriter(std::filesystem::path path, PlyWriterOptions options);
  std::uint64_t addVertex(const glm::dvec3& p, const glm::vec3& n, std::uint32_t rgba) override;
  void addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) override;
  std::uint64_t vertexCount() const override { return mVertices; }
  std::uint64_t faceCount() const override { return mFaces; }
  void finish();

 private:
  std::filesystem::path mPath;
  PlyWriterOptions mOptions;
  TempFile mVertexData;
  TempFile mFaceData;
  std::uint64_t mVertices = 0;
  std::uint64_t mFaces = 0;
};

}  // namespace fv
