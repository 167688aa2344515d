#include <fv/gen/ObjWriter.h>

#include <fv/format/Color.h>

#include <charconv>

namespace fv {
namespace {

template <class T>
void appendNumber(std::string& s, T v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest digits that read back the same
  s.push_back(' ');
  s.append(buf, r.ptr);
}

}  // namespace

ObjWriter::ObjWriter(std::filesystem::path path, MeshFileOptions options)
    : mOptions(std::move(options)), mOut(std::move(path)) {
  if (!mOptions.comment.empty()) {
    const std::string line = "# " + mOptions.comment + "\n";
    mOut.write(line.data(), line.size());
  }
}

std::uint64_t ObjWriter::addVertex(const glm::dvec3& p, const glm::vec3& n, std::uint32_t rgba) {
  const glm::dvec3 q = p + mOptions.offset;
  mLine.clear();  // (assigning a literal here trips GCC 12's -Wrestrict)
  mLine.push_back('v');
  for (int k = 0; k < 3; ++k) appendNumber(mLine, q[k]);
  // From 0 to 1: bytes would read as unit values where no channel is over 1.
  for (int k = 0; k < 3; ++k) appendNumber(mLine, static_cast<float>(rgbaChannel(rgba, k) / 255.0));
  mLine += "\nvn";
  for (int k = 0; k < 3; ++k) appendNumber(mLine, n[k]);
  mLine.push_back('\n');
  mOut.write(mLine.data(), mLine.size());
  return mVertices++;
}

void ObjWriter::addFace(std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  mLine.clear();
  mLine.push_back('f');
  for (const std::uint64_t i : {a, b, c}) {
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, i + 1);
    mLine.push_back(' ');
    mLine.append(buf, r.ptr);
    mLine.append("//");
    mLine.append(buf, r.ptr);
  }
  mLine.push_back('\n');
  mOut.write(mLine.data(), mLine.size());
  ++mFaces;
}

void ObjWriter::finish() { mOut.commit(); }

}  // namespace fv
