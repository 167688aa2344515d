#pragma once
// Writes a MeshBuilder's output as Wavefront OBJ: `v x y z r g b` (positions in
// double, shortest round-trip digits; colours from 0 to 1), `vn`, and `f a//a b//b
// c//c`. A generator's faces only name vertices made before them, so the lines
// stream in the order they come, and nothing is held.

#include <fv/core/AtomicFile.h>
#include <fv/gen/MeshFileWriter.h>

#include <filesystem>
#include <string>

namespace fv {

class ObjWriter final : public MeshFileWriter {
 public:
  ObjWriter(std::filesystem::path path, MeshFileOptions options);
  std::uint64_t addVertex(const glm::dvec3& p, const glm::vec3& n, std::uint32_t rgba) override;
  void addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) override;
  void finish() override;

 private:
  MeshFileOptions mOptions;
  AtomicFile mOut;
  std::string mLine;
};

}  // namespace fv
