#include <fv/gen/StlWriter.h>

#include <fv/core/Error.h>
#include <fv/format/Color.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <cstring>

namespace fv {
namespace {

constexpr std::size_t kHeaderBytes = 80;

void putFloat(unsigned char*& at, float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  for (int k = 0; k < 4; ++k) *at++ = static_cast<unsigned char>(u >> (8 * k));  // little-endian, as STL is
}

}  // namespace

StlWriter::StlWriter(std::filesystem::path path, MeshFileOptions options) : mOut(std::move(path)) {
  if (options.offset != glm::dvec3(0.0))
    throw errorInFile(mOut.path().string(), "STL holds float positions, which an offset would take the model's detail from: write PLY or OBJ");
  // A header beginning "solid" would read as ASCII to some readers.
  std::string header = options.comment.empty() ? "binary STL" : options.comment;
  if (header.rfind("solid", 0) == 0) header.insert(0, "binary ");
  header.resize(kHeaderBytes, ' ');
  mOut.write(header.data(), header.size());
  const unsigned char count[4] = {};
  mOut.write(count, 4);  // patched by finish()
}

std::uint64_t StlWriter::addVertex(const glm::dvec3& p, const glm::vec3& n, std::uint32_t rgba) {
  (void)n;  // a facet's normal is its winding's
  mTable.push_back({{static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)}, rgba});
  return mVertices++;
}

void StlWriter::addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  if (a >= mVertices || b >= mVertices || c >= mVertices)
    throw Error("StlWriter: a face names a vertex not yet added");
  const Vertex* v[3] = {&mTable[a], &mTable[b], &mTable[c]};
  const auto at = [&](int k) { return glm::dvec3(v[k]->p[0], v[k]->p[1], v[k]->p[2]); };
  glm::dvec3 n = glm::cross(at(1) - at(0), at(2) - at(0));
  const double len = glm::length(n);
  n = std::isfinite(len) && len > 0.0 ? n / len : glm::dvec3(0.0);
  unsigned char rec[50];
  unsigned char* o = rec;
  for (int k = 0; k < 3; ++k) putFloat(o, static_cast<float>(n[k]));
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < 3; ++i) putFloat(o, v[k]->p[i]);
  unsigned channel[3];
  for (int i = 0; i < 3; ++i) {
    const unsigned sum = rgbaChannel(v[0]->rgba, i) + rgbaChannel(v[1]->rgba, i) + rgbaChannel(v[2]->rgba, i);
    channel[i] = (sum * 31u + 3u * 255u / 2u) / (3u * 255u);  // the mean, rounded to 5 bits
  }
  const unsigned attr = 0x8000u | channel[0] << 10 | channel[1] << 5 | channel[2];
  *o++ = static_cast<unsigned char>(attr & 0xff);
  *o++ = static_cast<unsigned char>(attr >> 8);
  mOut.write(rec, sizeof rec);
  ++mFaces;
}

void StlWriter::finish() {
  if (mFaces > 0xFFFFFFFFull) throw errorInFile(mOut.path().string(), "more than 4294967295 triangles: beyond binary STL's count");
  unsigned char count[4];
  for (int k = 0; k < 4; ++k) count[k] = static_cast<unsigned char>(mFaces >> (8 * k));
  mOut.writeAt(kHeaderBytes, count, 4);
  mOut.commit();
}

}  // namespace fv
