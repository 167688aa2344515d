#pragma once
// Writes a MeshBuilder's output as binary little-endian PLY. Vertices and faces
// stream to two scratch files (the counts belong in the header, before the data),
// and the PLY is assembled atomically at finish(): an interrupted run leaves
// nothing at the output path.

#include <fv/core/TempFile.h>
#include <fv/gen/MeshFileWriter.h>

#include <filesystem>

namespace fv {

class PlyWriter final : public MeshFileWriter {
 public:
  PlyWriter(std::filesystem::path path, MeshFileOptions options);
  std::uint64_t addVertex(const glm::dvec3& p, const glm::vec3& n, std::uint32_t rgba) override;
  void addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) override;
  void finish() override;

 private:
  std::filesystem::path mPath;
  MeshFileOptions mOptions;
  TempFile mVertexData;
  TempFile mFaceData;
};

}  // namespace fv
