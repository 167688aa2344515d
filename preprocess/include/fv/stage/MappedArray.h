#pragma once
// A large array that need not stay resident: small arrays live in anonymous memory,
// large ones in an unlinked temporary file mapped shared, so trim() can drop their
// pages from the resident set (the page cache keeps them) and a reader of a 100M-
// triangle PLY stays within a fixed RSS. The file is unlinked at creation: a killed
// process leaves nothing behind. Either way an array starts as zeros, untouched.

#include <cstddef>
#include <cstdint>
#include <filesystem>

namespace fv {

class MappedBytes {
 public:
  // Arrays of at least `fileThreshold` bytes go to a temporary file in `tempDir`.
  MappedBytes(std::uint64_t bytes, const std::filesystem::path& tempDir,
              std::uint64_t fileThreshold = 256ull << 20);
  ~MappedBytes();
  MappedBytes(const MappedBytes&) = delete;
  MappedBytes& operator=(const MappedBytes&) = delete;

  void* data() const { return mData; }
  std::uint64_t bytes() const { return mBytes; }
  bool fileBacked() const { return mFileBacked; }
  // Releases resident pages of a file-backed array; contents are kept. No-op otherwise.
  void trim();

 private:
  void* mData = nullptr;
  std::uint64_t mBytes = 0;
  std::uint64_t mMapped = 0;
  bool mFileBacked = false;
};

template <class T>
class MappedArray {
 public:
  MappedArray(std::uint64_t count, const std::filesystem::path& tempDir,
              std::uint64_t fileThreshold = 256ull << 20)
      : mBytes(count * sizeof(T), tempDir, fileThreshold), mCount(count) {}
  T& operator[](std::uint64_t i) { return static_cast<T*>(mBytes.data())[i]; }
  const T& operator[](std::uint64_t i) const { return static_cast<const T*>(mBytes.data())[i]; }
  T* data() { return static_cast<T*>(mBytes.data()); }
  std::uint64_t size() const { return mCount; }
  void trim() { mBytes.trim(); }
  bool fileBacked() const { return mBytes.fileBacked(); }

 private:
  MappedBytes mBytes;
  std::uint64_t mCount;
};

}  // namespace fv
