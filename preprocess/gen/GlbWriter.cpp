#include <fv/gen/GlbWriter.h>

#include <fv/core/Error.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstring>
#include <string>

namespace fv {
namespace {

constexpr std::uint64_t kHeaderBytes = 12;
constexpr std::uint64_t kJsonBytes = 4096;  // reserved for the JSON chunk, padded with blanks
constexpr std::uint64_t kBinStart = kHeaderBytes + 8 + kJsonBytes + 8;

void put32(unsigned char* at, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) at[k] = static_cast<unsigned char>(v >> (8 * k));
}

}  // namespace

GlbWriter::GlbWriter(std::filesystem::path path, MeshFileOptions options) : mOut(std::move(path)), mOptions(std::move(options)) {
  const std::string reserved(kBinStart, '\0');
  mOut.write(reserved.data(), reserved.size());  // header, JSON and the BIN chunk's header: filled in by finish()
}

std::uint64_t GlbWriter::addVertex(const glm::dvec3& p, const glm::vec3& n, std::uint32_t rgba) {
  // The offset is the node's translation; the positions stay the generator's.
  const std::array<float, 3> f{static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
  for (int k = 0; k < 3; ++k) {
    mMin[k] = mPositions.empty() ? f[k] : std::min(mMin[k], f[k]);
    mMax[k] = mPositions.empty() ? f[k] : std::max(mMax[k], f[k]);
  }
  mPositions.push_back(f);
  mNormals.push_back({n.x, n.y, n.z});
  mColours.push_back(rgba);
  return mVertices++;
}

void GlbWriter::addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  if (a >= mVertices || b >= mVertices || c >= mVertices) throw Error("GlbWriter: a face names a vertex not yet added");
  unsigned char idx[12];
  put32(idx, static_cast<std::uint32_t>(a));
  put32(idx + 4, static_cast<std::uint32_t>(b));
  put32(idx + 8, static_cast<std::uint32_t>(c));
  mOut.write(idx, sizeof idx);
  ++mFaces;
}

void GlbWriter::finish() {
  const std::string name = mOut.path().string();
  if (mVertices > 0xFFFFFFFFull) throw errorInFile(name, "more than 2^32 vertices: beyond 32-bit glTF indices");
  const std::uint64_t indexBytes = 12 * mFaces, vec3Bytes = 12 * mVertices, colourBytes = 4 * mVertices;
  const std::uint64_t binBytes = indexBytes + 2 * vec3Bytes + colourBytes, total = kBinStart + binBytes;
  if (total > 0xFFFFFFFFull) throw errorInFile(name, "a GLB of more than 4 GB, beyond its 32-bit length: write PLY or OBJ");
  static_assert(sizeof(std::array<float, 3>) == 12);
  mOut.write(mPositions.data(), vec3Bytes);
  mOut.write(mNormals.data(), vec3Bytes);
  mOut.write(mColours.data(), colourBytes);  // RGBA bytes in order, as packRgba lays them out little-endian

  using Json = nlohmann::json;
  Json node = {{"mesh", 0}};
  if (mOptions.offset != glm::dvec3(0.0)) node["translation"] = {mOptions.offset.x, mOptions.offset.y, mOptions.offset.z};
  const auto view = [](std::uint64_t offset, std::uint64_t length, int target) {
    return Json{{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}, {"target", target}};
  };
  Json gltf = {
      {"asset", {{"version", "2.0"}, {"generator", mOptions.comment.empty() ? "fv-gen" : mOptions.comment}}},
      {"scene", 0},
      {"scenes", Json::array({{{"nodes", {0}}}})},
      {"nodes", Json::array({node})},
      {"meshes", Json::array({{{"primitives", Json::array({{{"attributes", {{"POSITION", 1}, {"NORMAL", 2}, {"COLOR_0", 3}}},
                                                              {"indices", 0}, {"mode", 4}}})}}})},
      {"buffers", Json::array({{{"byteLength", binBytes}}})},
      {"bufferViews", Json::array({view(0, indexBytes, 34963), view(indexBytes, vec3Bytes, 34962),
                                   view(indexBytes + vec3Bytes, vec3Bytes, 34962), view(indexBytes + 2 * vec3Bytes, colourBytes, 34962)})},
      {"accessors", Json::array({{{"bufferView", 0}, {"componentType", 5125}, {"count", 3 * mFaces}, {"type", "SCALAR"}},
                                 {{"bufferView", 1}, {"componentType", 5126}, {"count", mVertices}, {"type", "VEC3"},
                                  {"min", {mMin[0], mMin[1], mMin[2]}}, {"max", {mMax[0], mMax[1], mMax[2]}}},
                                 {{"bufferView", 2}, {"componentType", 5126}, {"count", mVertices}, {"type", "VEC3"}},
                                 {{"bufferView", 3}, {"componentType", 5121}, {"normalized", true}, {"count", mVertices}, {"type", "VEC4"}}})}};
  std::string json = gltf.dump();
  if (json.size() > kJsonBytes) throw errorInFile(name, "the glTF JSON outgrew its " + std::to_string(kJsonBytes) + " bytes (a long comment?)");
  json.resize(kJsonBytes, ' ');
  unsigned char head[kHeaderBytes + 8];
  put32(head, 0x46546C67);  // "glTF"
  put32(head + 4, 2);
  put32(head + 8, static_cast<std::uint32_t>(total));
  put32(head + 12, static_cast<std::uint32_t>(kJsonBytes));
  put32(head + 16, 0x4E4F534A);  // JSON
  mOut.writeAt(0, head, sizeof head);
  mOut.writeAt(kHeaderBytes + 8, json.data(), json.size());
  unsigned char bin[8];
  put32(bin, static_cast<std::uint32_t>(binBytes));
  put32(bin + 4, 0x004E4942);  // BIN
  mOut.writeAt(kBinStart - 8, bin, sizeof bin);
  mOut.commit();
}

}  // namespace fv
