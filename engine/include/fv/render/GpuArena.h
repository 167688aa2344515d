#pragma once
// The GPU cache's storage: a few large GL buffers ("pages", each no larger than
// one shader storage block may be: 128 MB on llvmpipe), sub-allocated, so one
// compute dispatch per page reaches every resident node through offsets in a
// descriptor table, instead of one dispatch per node. First-fit over free lists
// ordered by offset, with coalescing; 256-byte alignment (enough for any vertex
// stream and SSBO binding offset). Pages are created as the cache fills, so an
// idle budget costs nothing (on llvmpipe GPU buffers are this process's memory).
// Given a SharedGlContext, the first page is made with the arena and a worker
// thread makes the others there, one page ahead of need (when less than half a page
// is left free), so no frame waits for one. Render thread only, but for that worker.

#include <epoxy/gl.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

namespace fv {

class SharedGlContext;

struct ArenaBlock {
  std::uint32_t page = 0;
  std::uint64_t offset = 0;  // within the page
};

class GpuArena {
 public:
  static constexpr std::uint64_t kAlignment = 256;

  // Up to `capacityBytes` in pages of at most the GL limit for shader storage blocks
  // (and of at most `maxPageBytes` when not 0); none is allocated until needed. With
  // `pageContext` (which must outlive the arena; arenas may share one) the first page
  // is made here and the others on a worker thread.
  explicit GpuArena(std::uint64_t capacityBytes, SharedGlContext* pageContext = nullptr, std::uint64_t maxPageBytes = 0);
  ~GpuArena();
  GpuArena(const GpuArena&) = delete;
  GpuArena& operator=(const GpuArena&) = delete;

  std::uint32_t pages() const { return static_cast<std::uint32_t>(mPages.size()); }
  GLuint buffer(std::uint32_t page) const { return mPages[page].buffer; }
  std::uint64_t pageBytes() const { return mPageBytes; }
  std::uint64_t capacity() const { return mPageBytes * mMaxPages; }
  // What the arena was made for: capacity() is that, rounded to whole 256-byte page
  // sizes (so up to a few KB less), or less once the GL refused a page.
  std::uint64_t requestedBytes() const { return mRequestedBytes; }
  // Including the pages the worker made that no allocation has taken yet: they are
  // memory all the same.
  std::uint64_t allocatedBytes() const { return mPageBytes * (mPages.size() - mWorkerPages + mMade.load()); }
  std::uint64_t used() const { return mUsed; }
  // An aligned block of at least `bytes`; false when no free block is large enough
  // and every page exists. When a page is missing: without a worker it is made here
  // and now (whatever `mayStall`); with one, the worker is asked for it, and
  // allocate then waits for it when `mayStall`, or returns false while growing().
  // Should the worker fail, pages are made here from then on. Throws fv::Error when
  // the GL cannot create a needed page.
  bool allocate(std::uint64_t bytes, ArenaBlock* out, bool mayStall = true);
  // A page is being made by the worker: a failed allocate() will succeed later.
  bool growing() const { return mRequested > 0; }
  // Pages the worker made (the rest were made on the render thread).
  std::uint32_t workerPages() const { return mWorkerPages; }
  void release(const ArenaBlock& block);
  void upload(const ArenaBlock& block, const void* data, std::uint64_t bytes);

 private:
  struct Page {
    GLuint buffer = 0;
    std::map<std::uint64_t, std::uint64_t> free;   // offset -> size
    std::map<std::uint64_t, std::uint64_t> taken;  // offset -> size
  };
  bool allocateIn(std::uint32_t page, std::uint64_t need, ArenaBlock* out);
  void addPage(GLuint buffer);
  // Adopts the pages the worker finished, and notes its failure.
  void adoptReady();
  // Asks the worker for one more page when less than half a page is left free.
  void requestAhead();
  void requestPage();
  void runWorker(SharedGlContext* context);

  std::vector<Page> mPages;
  std::uint64_t mPageBytes = 0;
  std::uint64_t mRequestedBytes = 0;
  std::uint64_t mMaxPages = 0;
  std::uint64_t mUsed = 0;
  std::uint32_t mRequested = 0;  // pages asked of the worker and not adopted yet
  std::uint32_t mWorkerPages = 0;  // adopted
  std::atomic<std::uint32_t> mMade{0};  // made by the worker, adopted or not

  // The page worker (none without a context, or when one page is all there is).
  // Shared with it under mMutex: mWanted, mReady, mFailed, mStop.
  bool mWorkerFailed = false;  // it could not make a page: no more asked of it
  std::thread mWorker;
  std::mutex mMutex;
  std::condition_variable mWake;
  std::uint32_t mWanted = 0;
  std::vector<GLuint> mReady;
  bool mFailed = false;
  bool mStop = false;
};

}  // namespace fv
