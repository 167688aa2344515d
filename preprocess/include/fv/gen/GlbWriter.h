#pragma once
// Writes a MeshBuilder's output as a binary glTF 2.0 (.glb): one mesh, one triangle
// primitive with POSITION, NORMAL and COLOR_0 (RGBA bytes, normalized) and 32-bit
// indices, under one node whose translation is the offset (positions are float
// relative to it; the node's translation is double in the JSON, so an offset keeps
// the model's detail). The indices are written as faces come; the vertices are
// held (28 bytes a vertex) and written after them at the end, when the JSON, in a
// space reserved for it ahead of the data, is filled in.

#include <fv/core/AtomicFile.h>
#include <fv/gen/MeshFileWriter.h>

#include <array>
#include <filesystem>
#include <vector>

namespace fv {

class GlbWriter final : public MeshFileWriter {
 public:
  GlbWriter(std::filesystem::path path, MeshFileOptions options);
  std::uint64_t addVertex(const glm::dvec3& p, const glm::vec3& n, std::uint32_t rgba) override;
  void addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) override;
  void finish() override;

 private:
  AtomicFile mOut;
  MeshFileOptions mOptions;
  std::vector<std::array<float, 3>> mPositions, mNormals;
  std::vector<std::uint32_t> mColours;
  std::array<float, 3> mMin{}, mMax{};
};

}  // namespace fv
