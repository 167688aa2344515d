#include <fv/core/TempFile.h>

#include <fv/core/Error.h>

#include <unistd.h>

#include <cstdlib>

namespace fv {

TempFile::TempFile(const std::filesystem::path& dir, std::size_t bufferBytes) : mCapacity(bufferBytes) {
  const std::filesystem::path d = dir.empty() ? std::filesystem::temp_directory_path() : dir;
  std::string pattern = (d / "fv-scratch-XXXXXX").string();
  mFd = ::mkstemp(pattern.data());
  if (mFd < 0) throw errorInFile(pattern, "cannot create scratch file: " + lastSystemError());
  ::unlink(pattern.c_str());
  mBuffer.reserve(mCapacity);
}

TempFile::~TempFile() {
  if (mFd >= 0) ::close(mFd);
}

void TempFile::append(const void* data, std::size_t bytes) {
  if (mBuffer.size() + bytes > mCapacity) flush();
  mBuffer.append(static_cast<const char*>(data), bytes);
  mSize += bytes;
}

void TempFile::flush() {
  std::size_t done = 0;
  while (done < mBuffer.size()) {
    const ssize_t n = ::write(mFd, mBuffer.data() + done, mBuffer.size() - done);
    if (n < 0) throw Error("scratch file write failed: " + lastSystemError());
    done += static_cast<std::size_t>(n);
  }
  mBuffer.clear();
}

void TempFile::read(std::uint64_t offset, void* out, std::size_t bytes) const {
  std::size_t done = 0;
  auto* p = static_cast<char*>(out);
  while (done < bytes) {
    const ssize_t n = ::pread(mFd, p + done, bytes - done, static_cast<off_t>(offset + done));
    if (n <= 0) throw Error("scratch file read failed: " + lastSystemError());
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace fv
