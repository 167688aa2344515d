#include <fv/render/GpuArena.h>

#include <fv/core/Error.h>

#include <algorithm>

namespace fv {

GpuArena::GpuArena(std::uint64_t capacity) {
  GLint64 limit = 0;
  glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &limit);
  const std::uint64_t maxPage = limit > 0 ? std::uint64_t(limit) : (128ull << 20);
  const std::uint64_t pages = std::max<std::uint64_t>(1, (capacity + maxPage - 1) / maxPage);
  mPageBytes = std::max<std::uint64_t>(kAlignment, (capacity + pages - 1) / pages / kAlignment * kAlignment);
  mPageBytes = std::min(mPageBytes, maxPage / kAlignment * kAlignment);
  mMaxPages = pages;
}

GpuArena::~GpuArena() {
  for (Page& p : mPages)
    if (p.buffer) glDeleteBuffers(1, &p.buffer);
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

bool GpuArena::allocate(std::uint64_t bytes, ArenaBlock* out) {
  const std::uint64_t need = std::max<std::uint64_t>(kAlignment, (bytes + kAlignment - 1) / kAlignment * kAlignment);
  if (need > mPageBytes) return false;
  for (std::uint32_t pi = 0; pi < mPages.size(); ++pi)
    if (allocateIn(pi, need, out)) return true;
  if (mPages.size() >= mMaxPages) return false;
  Page& p = mPages.emplace_back();
  glCreateBuffers(1, &p.buffer);
  glNamedBufferStorage(p.buffer, static_cast<GLsizeiptr>(mPageBytes), nullptr, GL_DYNAMIC_STORAGE_BIT);
  if (glGetError() != GL_NO_ERROR) {
    glDeleteBuffers(1, &p.buffer);
    mPages.pop_back();
    throw Error("cannot allocate " + std::to_string(mPageBytes >> 20) + " MB more of GPU cache");
  }
  p.free.emplace(0, mPageBytes);
  return allocateIn(static_cast<std::uint32_t>(mPages.size() - 1), need, out);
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
