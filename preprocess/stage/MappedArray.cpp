#include <fv/stage/MappedArray.h>

#include <fv/core/Error.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

namespace fv {

MappedBytes::MappedBytes(std::uint64_t bytes, const std::filesystem::path& tempDir, std::uint64_t fileThreshold)
    : mBytes(bytes) {
  mMapped = bytes ? bytes : 1;
  if (bytes >= fileThreshold) {
    const std::filesystem::path dir = tempDir.empty() ? std::filesystem::temp_directory_path() : tempDir;
    std::string pattern = (dir / "fv-array-XXXXXX").string();
    const int fd = ::mkstemp(pattern.data());
    if (fd < 0) throw errorInFile(pattern, "cannot create temporary file: " + lastSystemError());
    ::unlink(pattern.c_str());
    if (::ftruncate(fd, static_cast<off_t>(mMapped)) != 0) {
      ::close(fd);
      throw errorInFile(pattern, "cannot size temporary file: " + lastSystemError());
    }
    mData = ::mmap(nullptr, mMapped, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    ::close(fd);
    mFileBacked = true;
  } else {
    mData = ::mmap(nullptr, mMapped, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  }
  if (mData == MAP_FAILED) {
    mData = nullptr;
    throw Error("cannot map " + std::to_string(bytes) + " bytes: " + lastSystemError());
  }
}

MappedBytes::~MappedBytes() {
  if (mData) ::munmap(mData, mMapped);
}

void MappedBytes::trim() {
  // For a shared file mapping MADV_DONTNEED only unmaps: later reads fault the pages
  // back from the page cache with their contents intact.
  if (mFileBacked && mData) ::madvise(mData, mMapped, MADV_DONTNEED);
}

}  // namespace fv
