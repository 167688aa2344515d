#pragma once
// The GPU cache's storage: a few large GL buffers ("pages", each no larger than
// one shader storage block may be: 128 MB on llvmpipe), sub-allocated, so one
// compute dispatch per page reaches every resident node through offsets in a
// descriptor table, instead of one dispatch per node. First-fit over free lists
// ordered by offset, with coalescing; 256-byte alignment (enough for any vertex
// stream and SSBO binding offset). Pages are created as the cache fills, so an
// idle budget costs nothing (on llvmpipe GPU buffers are this process's memory).
// Render thread only.

#include <epoxy/gl.h>

#include <cstdint>
#include <map>
#include <vector>

namespace fv {

struct ArenaBlock {
  std::uint32_t page = 0;
  std::uint64_t offset = 0;  // within the page
};

class GpuArena {
 public:
  static constexpr std::uint64_t kAlignment = 256;

  // Up to `capacityBytes` in pages of at most the GL limit for shader storage blocks;
  // none is allocated until needed.
  explicit GpuArena(std::uint64_t capacityBytes);
  ~GpuArena();
  GpuArena(const GpuArena&) = delete;
  GpuArena& operator=(const GpuArena&) = delete;

  std::uint32_t pages() const { return static_cast<std::uint32_t>(mPages.size()); }
  GLuint buffer(std::uint32_t page) const { return mPages[page].buffer; }
  std::uint64_t pageBytes() const { return mPageBytes; }
  std::uint64_t capacity() const { return mPageBytes * mMaxPages; }
  std::uint64_t allocatedBytes() const { return mPageBytes * mPages.size(); }
  std::uint64_t used() const { return mUsed; }
  // An aligned block of at least `bytes`; false when no free block is large enough
  // and every page exists. Throws fv::Error when the GL cannot create a page.
  bool allocate(std::uint64_t bytes, ArenaBlock* out);
  void release(const ArenaBlock& block);
  void upload(const ArenaBlock& block, const void* data, std::uint64_t bytes);

 private:
  struct Page {
    GLuint buffer = 0;
    std::map<std::uint64_t, std::uint64_t> free;   // offset -> size
    std::map<std::uint64_t, std::uint64_t> taken;  // offset -> size
  };
  bool allocateIn(std::uint32_t page, std::uint64_t need, ArenaBlock* out);

  std::vector<Page> mPages;
  std::uint64_t mPageBytes = 0;
  std::uint64_t mMaxPages = 0;
  std::uint64_t mUsed = 0;
};

}  // namespace fv
