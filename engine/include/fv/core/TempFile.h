#pragma once
// An anonymous scratch file: created unlinked, so nothing is left behind even after
// kill -9. Appended to with buffering, read back with pread.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace fv {

class TempFile {
 public:
  explicit TempFile(const std::filesystem::path& dir = {}, std::size_t bufferBytes = 1u << 20);
  ~TempFile();
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;

  void append(const void* data, std::size_t bytes);
  // Flushes pending appends; required before read().
  void flush();
  // Reads exactly `bytes` at `offset` (throws fv::Error on short reads).
  void read(std::uint64_t offset, void* out, std::size_t bytes) const;
  std::uint64_t size() const { return mSize; }

 private:
  int mFd = -1;
  std::string mBuffer;
  std::size_t mCapacity;
  std::uint64_t mSize = 0;
};

}  // namespace fv
