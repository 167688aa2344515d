#pragma once
// Writes a MeshBuilder's output as binary STL: a facet a face, its normal by the
// winding, its colour the mean of its vertices' in 5 bits a channel (the VisCAM /
// SolidView attribute word, bit 15 set). Facets are written as faces come; the
// vertices' float positions and colours are held (16 bytes a vertex), since STL
// repeats them in every facet. Positions are float: no offset (fv/gen/MeshFileWriter.h).

#include <fv/core/AtomicFile.h>
#include <fv/gen/MeshFileWriter.h>

#include <array>
#include <filesystem>
#include <vector>

namespace fv {

class StlWriter final : public MeshFileWriter {
 public:
  StlWriter(std::filesystem::path path, MeshFileOptions options);
  std::uint64_t addVertex(const glm::dvec3& p, const glm::vec3& n, std::uint32_t rgba) override;
  void addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) override;
  void finish() override;

 private:
  struct Vertex {
    std::array<float, 3> p;
    std::uint32_t rgba;
  };
  AtomicFile mOut;
  std::vector<Vertex> mTable;
};

}  // namespace fv
