#pragma once
// A table that grows by doubling, for readers that learn their counts as they go
// (OBJ gives none up front). New entries are zero: MappedArray's memory is fresh
// anonymous or file pages, so a large table spills as MappedArray does.

#include <fv/stage/MappedArray.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>

namespace fv {

template <class T>
class GrowingTable {
 public:
  GrowingTable(std::filesystem::path tempDir, std::uint64_t spillBytes)
      : mTempDir(std::move(tempDir)), mSpillBytes(spillBytes) {}
  std::uint64_t size() const { return mSize; }
  T& operator[](std::uint64_t i) { return (*mArray)[i]; }
  const T& operator[](std::uint64_t i) const { return (*mArray)[i]; }
  void resize(std::uint64_t n) {
    if (n > capacity()) {
      const std::uint64_t cap = std::max<std::uint64_t>({n, 4096, capacity() * 2});
      auto next = std::make_unique<MappedArray<T>>(cap, mTempDir, mSpillBytes);
      // Copied a slice at a time, each slice's pages trimmed once written: the old
      // table and the whole new one resident together were a 20M-triangle file's peak.
      constexpr std::uint64_t kSlice = (64u << 20) / sizeof(T);
      for (std::uint64_t at = 0; at < mSize; at += kSlice) {
        const std::uint64_t count = std::min(kSlice, mSize - at);
        std::memcpy(static_cast<void*>(next->data() + at), mArray->data() + at, count * sizeof(T));
        next->trim();
      }
      mArray = std::move(next);
    }
    mSize = n;
  }
  void push(const T& v) {
    resize(mSize + 1);
    (*mArray)[mSize - 1] = v;
    // A file's vertices usually all come before its faces: trimmed as they are read
    // too, or the whole table would be resident before the first face.
    if ((mSize & ((1u << 22) - 1)) == 0) trim();
  }
  void trim() {
    if (mArray) mArray->trim();
  }
  // Bytes reserved, resident or not.
  std::uint64_t bytes() const { return capacity() * sizeof(T); }

 private:
  std::uint64_t capacity() const { return mArray ? mArray->size() : 0; }
  std::filesystem::path mTempDir;
  std::uint64_t mSpillBytes;
  std::unique_ptr<MappedArray<T>> mArray;
  std::uint64_t mSize = 0;
};

}  // namespace fv
