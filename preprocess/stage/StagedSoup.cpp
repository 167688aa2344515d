#include <fv/stage/StagedSoup.h>

#include <fv/core/Error.h>
#include <fv/format/Checksum.h>

#include <glm/common.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <limits>

namespace fv {

glm::vec3 SoupStore::boundsMin() const { return mCount ? mMin : glm::vec3(0.0f); }
glm::vec3 SoupStore::boundsMax() const { return mCount ? mMax : glm::vec3(0.0f); }

void SoupStore::grow(const StagedTriangle& t) {
  for (const auto& v : t.p) {
    mMin = glm::min(mMin, glm::vec3(v[0], v[1], v[2]));
    mMax = glm::max(mMax, glm::vec3(v[0], v[1], v[2]));
  }
  ++mCount;
}

SoupWriter::SoupWriter(const std::filesystem::path& path) : mFile(path) {
  SoupHeader placeholder{};
  mFile.write(&placeholder, sizeof placeholder);
}

void SoupWriter::setOrigin(const glm::dvec3& origin) { mOrigin = origin; }

void SoupWriter::add(const StagedTriangle& t) {
  grow(t);
  mFile.write(&t, sizeof t);
}

void SoupWriter::finish() {
  SoupHeader h{};
  std::memcpy(h.magic, kSoupMagic, sizeof h.magic);
  h.version = kSoupVersion;
  h.headerBytes = sizeof(SoupHeader);
  h.recordBytes = sizeof(StagedTriangle);
  h.triangleCount = mCount;
  for (int i = 0; i < 3; ++i) {
    h.origin[i] = mOrigin[i];
    h.boundsMin[i] = boundsMin()[i];
    h.boundsMax[i] = boundsMax()[i];
  }
  h.headerCrc = crc32c(&h, offsetof(SoupHeader, headerCrc));
  mFile.writeAt(0, &h, sizeof h);
  mFile.commit();
}

SoupReader::SoupReader(const std::filesystem::path& path) : mPath(path) {
  mFd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (mFd < 0) throw errorInFile(path.string(), "cannot open: " + lastSystemError());
  const ssize_t n = ::pread(mFd, &mHeader, sizeof mHeader, 0);
  if (n != static_cast<ssize_t>(sizeof mHeader))
    throw errorAtByte(path.string(), 0, "truncated staged-soup header");
  if (std::memcmp(mHeader.magic, kSoupMagic, sizeof kSoupMagic) != 0)
    throw errorAtByte(path.string(), 0, "not a staged soup (bad magic)");
  if (mHeader.version != kSoupVersion)
    throw errorAtByte(path.string(), 8, "unsupported staged-soup version " + std::to_string(mHeader.version));
  if (mHeader.headerCrc != crc32c(&mHeader, offsetof(SoupHeader, headerCrc)))
    throw errorAtByte(path.string(), offsetof(SoupHeader, headerCrc), "staged-soup header checksum mismatch");
  if (mHeader.headerBytes != sizeof(SoupHeader) || mHeader.recordBytes != sizeof(StagedTriangle))
    throw errorAtByte(path.string(), 12, "unexpected staged-soup record layout");
  const off_t size = ::lseek(mFd, 0, SEEK_END);
  const std::uint64_t expected = sizeof(SoupHeader) + mHeader.triangleCount * sizeof(StagedTriangle);
  if (size < 0 || static_cast<std::uint64_t>(size) != expected)
    throw errorInFile(path.string(), "staged soup is " + std::to_string(size) + " bytes, header promises " +
                                         std::to_string(expected));
}

SoupReader::~SoupReader() {
  if (mFd >= 0) ::close(mFd);
}

std::size_t SoupReader::read(StagedTriangle* out, std::size_t max) {
  const std::uint64_t left = mHeader.triangleCount - mNext;
  const std::size_t want = static_cast<std::size_t>(left < max ? left : max);
  if (want == 0) return 0;
  const std::uint64_t offset = sizeof(SoupHeader) + mNext * sizeof(StagedTriangle);
  std::size_t done = 0;
  const std::size_t bytes = want * sizeof(StagedTriangle);
  auto* dst = reinterpret_cast<char*>(out);
  while (done < bytes) {
    const ssize_t n = ::pread(mFd, dst + done, bytes - done, static_cast<off_t>(offset + done));
    if (n <= 0) throw errorAtByte(mPath.string(), offset + done, "read failed: " + lastSystemError());
    done += static_cast<std::size_t>(n);
  }
  mNext += want;
  return want;
}

void SoupReader::rewind() { mNext = 0; }

}  // namespace fv
