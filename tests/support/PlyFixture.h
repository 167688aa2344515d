#pragma once
// Builds small PLY files in any encoding and property layout, for reader tests.

#include <cstdint>
#include <string>
#include <vector>

namespace fv::test {

struct PlyVertex {
  double x, y, z;
  float nx = 0, ny = 0, nz = 1;
  std::uint8_t r = 255, g = 255, b = 255;
};

struct PlyFixture {
  enum class Encoding { Ascii, Little, Big };
  Encoding encoding = Encoding::Little;
  bool doublePositions = false;
  bool normals = true;
  bool colors = true;
  bool floatColors = false;
  bool reversedProperties = false;  // colours, normals, then z y x
  bool extraProperty = false;       // an unused "quality" property in between
  std::vector<PlyVertex> vertices;
  std::vector<std::vector<std::int64_t>> faces;

  std::string build() const;
};

// A unit square (two triangles as one quad face) plus one separate triangle.
PlyFixture sampleFixture();

}  // namespace fv::test
