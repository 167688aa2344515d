// The GPU cache's arena with and without its page worker, on a real GL context
// (pages are GL buffers; the worker makes them on a second, shared context).

#include "../support/GlTestWindow.h"

#include <fv/render/GpuArena.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

namespace {

constexpr std::uint64_t kPage = 1 << 20, kBlock = 256 << 10;

std::vector<std::uint8_t> pattern(int block) {
  std::vector<std::uint8_t> v(kBlock);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::uint8_t>(block * 37 + i * 13 + (i >> 9));
  return v;
}

// Fills the arena with 256 KB blocks, each holding its own pattern; `mayStall` as
// allocate's. Waits (bounded) while a page is on its way.
std::vector<fv::ArenaBlock> fill(fv::GpuArena& arena, bool mayStall) {
  std::vector<fv::ArenaBlock> blocks;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  for (;;) {
    fv::ArenaBlock b;
    if (arena.allocate(kBlock, &b, mayStall)) {
      const auto data = pattern(static_cast<int>(blocks.size()));
      arena.upload(b, data.data(), data.size());
      blocks.push_back(b);
      continue;
    }
    if (!arena.growing() || std::chrono::steady_clock::now() > deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return blocks;
}

void expectContents(const fv::GpuArena& arena, const std::vector<fv::ArenaBlock>& blocks) {
  std::vector<std::uint8_t> back(kBlock);
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    glGetNamedBufferSubData(arena.buffer(blocks[i].page), static_cast<GLintptr>(blocks[i].offset), kBlock, back.data());
    ASSERT_EQ(back, pattern(static_cast<int>(i))) << "block " << i;
  }
}

}  // namespace

TEST(GpuArena, PagesAreMadeWhenNeededOnTheRenderThreadWithoutAWorker) {
  FV_REQUIRE_GL();
  fv::GpuArena arena(4 * kPage, nullptr, kPage);
  EXPECT_EQ(arena.pages(), 0u);  // an idle budget costs nothing
  const auto blocks = fill(arena, false);
  EXPECT_EQ(blocks.size(), 16u);
  EXPECT_EQ(arena.pages(), 4u);
  EXPECT_EQ(arena.workerPages(), 0u);
  EXPECT_FALSE(arena.growing());
  expectContents(arena, blocks);
}

TEST(GpuArena, TheWorkerMakesEveryPageButTheFirstAndTheyHoldWhatIsUploaded) {
  FV_REQUIRE_GL();
  fv::SharedGlContext* context = fv::test::glTestWindow()->sharedContext();
  ASSERT_NE(context, nullptr);
  for (const bool mayStall : {false, true}) {
    fv::GpuArena arena(4 * kPage, context, kPage);
    EXPECT_EQ(arena.pages(), 1u);  // made with the arena, before any frame
    const auto blocks = fill(arena, mayStall);
    EXPECT_EQ(blocks.size(), 16u) << "mayStall " << mayStall;
    EXPECT_EQ(arena.pages(), 4u);  // never more than the capacity, however many were asked
    EXPECT_EQ(arena.workerPages(), 3u);
    EXPECT_EQ(arena.allocatedBytes(), 4 * kPage);
    EXPECT_FALSE(arena.growing());
    expectContents(arena, blocks);
    // Freed blocks are reused without a new page.
    arena.release(blocks[5]);
    fv::ArenaBlock again;
    ASSERT_TRUE(arena.allocate(kBlock, &again, false));
    EXPECT_EQ(again.page, blocks[5].page);
    EXPECT_EQ(again.offset, blocks[5].offset);
  }
}

TEST(GpuArena, ArenasAliveTogetherShareOneContext) {
  FV_REQUIRE_GL();
  // bench_render keeps a tolerance renderer and a full-resolution one open together.
  fv::SharedGlContext* context = fv::test::glTestWindow()->sharedContext();
  fv::GpuArena a(4 * kPage, context, kPage), b(3 * kPage, context, kPage);
  const auto blocksA = fill(a, false);
  const auto blocksB = fill(b, false);
  EXPECT_EQ(blocksA.size(), 16u);
  EXPECT_EQ(blocksB.size(), 12u);
  EXPECT_EQ(a.workerPages() + b.workerPages(), 5u);
  expectContents(a, blocksA);
  expectContents(b, blocksB);
}

TEST(GpuArena, OnePageArenaWithAContextMakesItUpFrontAndNeedsNoWorker) {
  FV_REQUIRE_GL();
  fv::GpuArena arena(kPage, fv::test::glTestWindow()->sharedContext(), kPage);
  EXPECT_EQ(arena.pages(), 1u);
  EXPECT_EQ(fill(arena, false).size(), 4u);
  EXPECT_EQ(arena.workerPages(), 0u);
  EXPECT_FALSE(arena.growing());
}
