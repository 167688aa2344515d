#include <fv/gen/PlyWriter.h>

#include <fv/core/AtomicFile.h>
#include <fv/core/Error.h>
#include <fv/format/Color.h>

#include <cstring>
#include <vector>

namespace fv {

PlyWriter::PlyWriter(std::filesystem::path path, MeshFileOptions options)
    : mPath(std::move(path)), mOptions(std::move(options)),
      mVertexData(mPath.parent_path().empty() ? std::filesystem::path(".") : mPath.parent_path()),
      mFaceData(mPath.parent_path().empty() ? std::filesystem::path(".") : mPath.parent_path()) {}

std::uint64_t PlyWriter::addVertex(const glm::dvec3& p, const glm::vec3& n, std::uint32_t rgba) {
  unsigned char rec[39];
  std::size_t o = 0;
  const glm::dvec3 q = p + mOptions.offset;
  if (mOptions.doublePositions) {
    std::memcpy(rec, &q, 24);
    o = 24;
  } else {
    const float f[3] = {static_cast<float>(q.x), static_cast<float>(q.y), static_cast<float>(q.z)};
    std::memcpy(rec, f, 12);
    o = 12;
  }
  std::memcpy(rec + o, &n, 12);
  o += 12;
  rec[o++] = rgbaChannel(rgba, 0);
  rec[o++] = rgbaChannel(rgba, 1);
  rec[o++] = rgbaChannel(rgba, 2);
  mVertexData.append(rec, o);
  return mVertices++;
}

void PlyWriter::addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  unsigned char rec[13];
  rec[0] = 3;
  const std::uint32_t idx[3] = {static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b),
                                static_cast<std::uint32_t>(c)};
  std::memcpy(rec + 1, idx, 12);
  mFaceData.append(rec, sizeof rec);
  ++mFaces;
}

void PlyWriter::finish() {
  if (mVertices > 0xFFFFFFFFull) throw Error("too many vertices for 32-bit PLY indices");
  std::string header = "ply\nformat binary_little_endian 1.0\n";
  if (!mOptions.comment.empty()) header += "comment " + mOptions.comment + "\n";
  const char* t = mOptions.doublePositions ? "double" : "float";
  header += "element vertex " + std::to_string(mVertices) + "\n";
  header += std::string("property ") + t + " x\nproperty " + t + " y\nproperty " + t + " z\n";
  header += "property float nx\nproperty float ny\nproperty float nz\n";
  header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  header += "element face " + std::to_string(mFaces) + "\n";
  header += "property list uchar uint vertex_indices\nend_header\n";

  mVertexData.flush();
  mFaceData.flush();
  AtomicFile out(mPath);
  out.write(header.data(), header.size());
  std::vector<char> buf(8u << 20);
  for (const TempFile* f : {&mVertexData, &mFaceData}) {
    for (std::uint64_t off = 0; off < f->size();) {
      const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(buf.size(), f->size() - off));
      f->read(off, buf.data(), n);
      out.write(buf.data(), n);
      off += n;
    }
  }
  out.commit();
}

}  // namespace fv
