#include <fv/render/GpuArena.h>

#include <fv/core/Error.h>
#include <fv/render/SharedGlContext.h>

#include <algorithm>

namespace fv {
namespace {

std::string pageFailure(std::uint64_t bytes) { return "cannot allocate " + std::to_string(bytes >> 20) + " MB more of GPU cache"; }

// A page (llvmpipe zero-fills it, which is what takes the time), or 0 when the GL has
// no room for it.
GLuint createPage(std::uint64_t bytes) {
  while (glGetError() != GL_NO_ERROR) {
  }  // an earlier call's error is not this page's
  GLuint buffer = 0;
  glCreateBuffers(1, &buffer);
  glNamedBufferStorage(buffer, static_cast<GLsizeiptr>(bytes), nullptr, GL_DYNAMIC_STORAGE_BIT);
  if (glGetError() == GL_NO_ERROR) return buffer;
  glDeleteBuffers(1, &buffer);
  return 0;
}

}  // namespace

GpuArena::GpuArena(std::uint64_t capacity, SharedGlContext* pageContext, std::uint64_t maxPageBytes)
    : mRequestedBytes(capacity) {
  GLint64 limit = 0;
  glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &limit);
  std::uint64_t maxPage = limit > 0 ? std::uint64_t(limit) : (128ull << 20);
  // The splat shaders address a page with 32-bit byte offsets.
  maxPage = std::min<std::uint64_t>(maxPage, (1ull << 32) - kAlignment);
  if (maxPageBytes) maxPage = std::min(maxPage, std::max(maxPageBytes, kAlignment));
  const std::uint64_t pages = std::max<std::uint64_t>(1, (capacity + maxPage - 1) / maxPage);
  mPageBytes = std::max<std::uint64_t>(kAlignment, (capacity + pages - 1) / pages / kAlignment * kAlignment);
  mPageBytes = std::min(mPageBytes, maxPage / kAlignment * kAlignment);
  mMaxPages = pages;
  if (pageContext) {
    // The first page now, before any frame: the roots need it at once, and made on
    // the worker it would leave the first frames (or a whole headless path, which
    // runs faster than real time) empty. The rest come ahead of need.
    const GLuint first = createPage(mPageBytes);
    if (!first) throw Error(pageFailure(mPageBytes));
    // Adopted before the worker starts: should adopting throw, no joinable thread
    // is left for an unwound constructor (the worker never touches mPages).
    try {
      addPage(first);
      if (mMaxPages > 1) mWorker = std::thread(&GpuArena::runWorker, this, pageContext);
    } catch (...) {
      glDeleteBuffers(1, &first);
      throw;
    }
  }
}

GpuArena::~GpuArena() {
  if (mWorker.joinable()) {
    {
      std::lock_guard lock(mMutex);
      mStop = true;
    }
    mWake.notify_all();
    mWorker.join();
    if (!mReady.empty()) glDeleteBuffers(static_cast<GLsizei>(mReady.size()), mReady.data());
  }
  for (Page& p : mPages)
    if (p.buffer) glDeleteBuffers(1, &p.buffer);
}

void GpuArena::runWorker(SharedGlContext* context) {
  std::unique_lock lock(mMutex);
  for (;;) {
    mWake.wait(lock, [&] { return mStop || mWanted > 0; });
    if (mStop) break;
    --mWanted;
    lock.unlock();
    GLuint buffer = 0;
    {
      // Current only while making the page, so that other arenas may share it.
      SharedGlContext::Scope current(*context);
      buffer = createPage(mPageBytes);
      // The render thread may use the page as soon as it sees its name: it must be
      // complete by then (objects shared between contexts).
      glFinish();
    }
    lock.lock();
    if (buffer) {
      mReady.push_back(buffer);
      ++mMade;
    } else {
      mFailed = true;
    }
    mWake.notify_all();
  }
}

void GpuArena::requestPage() {
  ++mRequested;
  {
    std::lock_guard lock(mMutex);
    ++mWanted;
  }
  mWake.notify_all();
}

void GpuArena::requestAhead() {
  if (!mWorker.joinable() || mWorkerFailed || mRequested > 0 || mPages.size() >= mMaxPages) return;
  if (allocatedBytes() - mUsed < mPageBytes / 2) requestPage();
}

void GpuArena::adoptReady() {
  if (!mWorker.joinable()) return;
  std::vector<GLuint> ready;
  bool failed = false;
  {
    std::lock_guard lock(mMutex);
    ready.swap(mReady);
    std::swap(failed, mFailed);
  }
  for (GLuint b : ready) {
    addPage(b);
    --mRequested;
    ++mWorkerPages;
  }
  if (failed) {
    // Only a page that is needed may fail the allocation, and then on this thread
    // (allocate); the worker asks no more.
    --mRequested;
    mWorkerFailed = true;
  }
}

void GpuArena::addPage(GLuint buffer) {
  Page& p = mPages.emplace_back();
  p.buffer = buffer;
  p.free.emplace(0, mPageBytes);
}

bool GpuArena::allocateIn(std::uint32_t pi, std::uint64_t need, ArenaBlock* out) {
  Page& p = mPages[pi];
  for (auto it = p.free.begin(); it != p.free.end(); ++it) {
    if (it->second < need) continue;
    const std::uint64_t at = it->first, size = it->second;
    p.free.erase(it);
    if (size > need) p.free.emplace(at + need, size - need);
    p.taken.emplace(at, need);
    mUsed += need;
    *out = ArenaBlock{pi, at};
    return true;
  }
  return false;
}

bool GpuArena::allocate(std::uint64_t bytes, ArenaBlock* out, bool mayStall) {
  const std::uint64_t need = std::max<std::uint64_t>(kAlignment, (bytes + kAlignment - 1) / kAlignment * kAlignment);
  if (need > mPageBytes) return false;
  adoptReady();
  for (std::uint32_t pi = 0; pi < mPages.size(); ++pi)
    if (allocateIn(pi, need, out)) {
      requestAhead();
      return true;
    }
  if (mRequested == 0 && mPages.size() >= mMaxPages) return false;  // every page exists
  const bool worker = mWorker.joinable() && !mWorkerFailed;
  if (worker) {
    if (mRequested == 0) requestPage();
    if (!mayStall) return false;
    {
      // This block cannot wait for a later frame: wait for the worker's page.
      std::unique_lock lock(mMutex);
      mWake.wait(lock, [&] { return !mReady.empty() || mFailed; });
    }
    adoptReady();
  }
  if (!worker || mWorkerFailed) {
    // No worker, or it could not make the page: make it here, where a failure is the
    // caller's.
    const GLuint buffer = createPage(mPageBytes);
    if (!buffer) {
      // The GL has no room for the budget asked (a --gpu-cache over what the device
      // holds): the arena stops at the pages it has, and the cache evicts within them.
      if (mPages.empty()) throw Error(pageFailure(mPageBytes));
      mMaxPages = mPages.size();
      return false;
    }
    addPage(buffer);
  }
  const bool ok = allocateIn(static_cast<std::uint32_t>(mPages.size() - 1), need, out);
  requestAhead();
  return ok;
}

void GpuArena::release(const ArenaBlock& b) {
  if (b.page >= mPages.size()) return;
  Page& p = mPages[b.page];
  const auto t = p.taken.find(b.offset);
  if (t == p.taken.end()) return;
  std::uint64_t at = t->first, size = t->second;
  p.taken.erase(t);
  mUsed -= size;
  auto next = p.free.lower_bound(at);
  if (next != p.free.end() && next->first == at + size) {
    size += next->second;
    next = p.free.erase(next);
  }
  if (next != p.free.begin()) {
    auto prev = std::prev(next);
    if (prev->first + prev->second == at) {
      at = prev->first;
      size += prev->second;
      p.free.erase(prev);
    }
  }
  p.free.emplace(at, size);
}

void GpuArena::upload(const ArenaBlock& b, const void* data, std::uint64_t bytes) {
  glNamedBufferSubData(mPages[b.page].buffer, static_cast<GLintptr>(b.offset), static_cast<GLsizeiptr>(bytes), data);
}

}  // namespace fv
