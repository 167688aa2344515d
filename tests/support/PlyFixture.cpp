#include "PlyFixture.h"

#include <algorithm>
#include <cstring>
#include <sstream>

namespace fv::test {
namespace {

template <class T>
void put(std::string& s, T v, bool big) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  s.append(b, sizeof(T));
}

}  // namespace

std::string PlyFixture::build() const {
  struct Prop {
    std::string type, name;
    int slot;  // 0..2 xyz, 3..5 normal, 6..8 colour, 9 extra
  };
  std::vector<Prop> props;
  const std::string pt = doublePositions ? "double" : "float";
  props.push_back({pt, "x", 0});
  props.push_back({pt, "y", 1});
  props.push_back({pt, "z", 2});
  if (extraProperty) props.push_back({"float", "quality", 9});
  if (normals) {
    props.push_back({"float", "nx", 3});
    props.push_back({"float", "ny", 4});
    props.push_back({"float", "nz", 5});
  }
  if (colors) {
    const std::string ct = floatColors ? "float" : "uchar";
    props.push_back({ct, "red", 6});
    props.push_back({ct, "green", 7});
    props.push_back({ct, "blue", 8});
  }
  if (reversedProperties) std::reverse(props.begin(), props.end());

  std::ostringstream h;
  h << "ply\nformat "
    << (encoding == Encoding::Ascii ? "ascii" : encoding == Encoding::Little ? "binary_little_endian" : "binary_big_endian")
    << " 1.0\ncomment made by PlyFixture\n";
  h << "element vertex " << vertices.size() << "\n";
  for (const auto& p : props) h << "property " << p.type << " " << p.name << "\n";
  h << "element face " << faces.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  std::string s = h.str();
  const bool big = encoding == Encoding::Big;
  for (const auto& v : vertices) {
    const double vals[10] = {v.x, v.y, v.z, v.nx, v.ny, v.nz, double(v.r), double(v.g), double(v.b), 0.5};
    for (const auto& p : props) {
      double x = vals[p.slot];
      if (p.slot >= 6 && p.slot <= 8 && floatColors) x /= 255.0;
      if (encoding == Encoding::Ascii) {
        std::ostringstream o;
        o.precision(17);
        if (p.type == "uchar") o << static_cast<int>(x);
        else o << x;
        s += o.str();
        s += ' ';
      } else if (p.type == "double") {
        put<double>(s, x, big);
      } else if (p.type == "float") {
        put<float>(s, static_cast<float>(x), big);
      } else {
        put<std::uint8_t>(s, static_cast<std::uint8_t>(x), big);
      }
    }
    if (encoding == Encoding::Ascii) s += "\n";
  }
  for (const auto& f : faces) {
    if (encoding == Encoding::Ascii) {
      s += std::to_string(f.size());
      for (auto i : f) {
        s += ' ';
        s += std::to_string(i);
      }
      s += "\n";
    } else {
      put<std::uint8_t>(s, static_cast<std::uint8_t>(f.size()), big);
      for (auto i : f) put<std::int32_t>(s, static_cast<std::int32_t>(i), big);
    }
  }
  return s;
}

PlyFixture sampleFixture() {
  PlyFixture f;
  f.vertices = {{0, 0, 0, 0, 0, 1, 255, 0, 0},   {1, 0, 0, 0, 0, 1, 0, 255, 0},  {1, 1, 0, 0, 0, 1, 0, 0, 255},
                {0, 1, 0, 0, 0, 1, 255, 255, 0}, {0, 0, 1, 1, 0, 0, 10, 20, 30}, {0, 1, 1, 1, 0, 0, 10, 20, 30},
                {0, 0, 2, 1, 0, 0, 10, 20, 30}};
  f.faces = {{0, 1, 2, 3}, {4, 5, 6}};
  return f;
}

}  // namespace fv::test
