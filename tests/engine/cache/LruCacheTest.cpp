#include <fv/cache/LruCache.h>
#include <fv/core/Random.h>

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

TEST(LruCache, EvictsLeastRecentlyUsedAndRefusesOversized) {
  std::vector<std::uint64_t> evicted;
  fv::LruCache<int> c(100, [&](std::uint64_t k, int&) { evicted.push_back(k); });
  for (std::uint64_t k = 1; k <= 4; ++k) EXPECT_TRUE(c.put(k, std::make_shared<int>(int(k)), 30));
  EXPECT_EQ(c.size(), 3u);  // 4 x 30 > 100: key 1 went
  EXPECT_EQ(evicted, std::vector<std::uint64_t>{1});
  EXPECT_NE(c.get(2), nullptr);  // 2 is now the most recent
  c.put(5, std::make_shared<int>(5), 30);
  EXPECT_FALSE(c.contains(3));
  EXPECT_TRUE(c.contains(2));
  EXPECT_FALSE(c.put(9, std::make_shared<int>(9), 101));
  EXPECT_EQ(c.stats().refused, 1u);
  EXPECT_LE(c.bytes(), 100u);
}

TEST(LruCache, LoweringTheBudgetEvictsAtOnce) {
  fv::LruCache<int> c(1000);
  for (std::uint64_t k = 0; k < 10; ++k) c.put(k, std::make_shared<int>(0), 100);
  EXPECT_EQ(c.bytes(), 1000u);
  c.setBudget(250);
  EXPECT_LE(c.bytes(), 250u);
  EXPECT_TRUE(c.contains(9));
  EXPECT_TRUE(c.contains(8));
  EXPECT_FALSE(c.contains(0));
}

TEST(LruCache, EvictedValuesStayAliveWhileInUse) {
  fv::LruCache<int> c(10);
  c.put(1, std::make_shared<int>(42), 10);
  std::shared_ptr<int> held = c.get(1);
  c.put(2, std::make_shared<int>(7), 10);
  EXPECT_FALSE(c.contains(1));
  EXPECT_EQ(*held, 42);
}

TEST(LruCache, WhatTheLastTwoFramesUsedIsNeverEvictedToMakeRoom) {
  std::vector<std::uint64_t> evicted;
  fv::LruCache<int> c(100, [&](std::uint64_t k, int&) { evicted.push_back(k); });
  c.beginFrame();  // frame 1
  for (std::uint64_t k = 1; k <= 3; ++k) EXPECT_TRUE(c.put(k, std::make_shared<int>(0), 30));
  // Full of this frame's entries: an insert that needs one of them is refused.
  EXPECT_FALSE(c.put(4, std::make_shared<int>(0), 30));
  EXPECT_EQ(c.stats().noRoom, 1u);
  EXPECT_FALSE(c.makeRoom(30));
  EXPECT_FALSE(c.evictOldest());
  EXPECT_EQ(c.roomBytes(), 10u);
  EXPECT_TRUE(evicted.empty());
  c.beginFrame();  // frame 2: frame 1's entries are still protected, and key 2 is used now
  const auto hits = c.stats().hits;
  EXPECT_TRUE(c.touch(2));  // used, without counting a hit
  EXPECT_EQ(c.stats().hits, hits);
  EXPECT_FALSE(c.touch(99));
  EXPECT_FALSE(c.put(4, std::make_shared<int>(0), 30));
  c.beginFrame();  // frame 3: keys 1 and 3 were last used two frames ago, key 2 one
  EXPECT_EQ(c.roomBytes(), 70u);
  EXPECT_TRUE(c.put(4, std::make_shared<int>(0), 30));  // evicts 1, the least recently used
  EXPECT_EQ(evicted, std::vector<std::uint64_t>{1});
  EXPECT_TRUE(c.put(5, std::make_shared<int>(0), 30));  // then 3
  EXPECT_EQ(evicted, (std::vector<std::uint64_t>{1, 3}));
  EXPECT_FALSE(c.put(6, std::make_shared<int>(0), 30));  // 2, 4 and 5 are protected
  // Room forced for a node a frame has promised to draw: protected entries go, least
  // recently used first, but not one held elsewhere (evicting it frees nothing).
  const std::shared_ptr<int> held = c.get(2);
  EXPECT_TRUE(c.makeRoom(30, true));
  EXPECT_EQ(evicted, (std::vector<std::uint64_t>{1, 3, 4}));
  EXPECT_TRUE(c.put(6, std::make_shared<int>(0), 30));
  EXPECT_TRUE(c.makeRoom(60, true));  // 5, then 6: 2 is held
  EXPECT_EQ(evicted, (std::vector<std::uint64_t>{1, 3, 4, 5, 6}));
  EXPECT_TRUE(c.contains(2));
  EXPECT_FALSE(c.makeRoom(80, true));  // only the held entry is left
  EXPECT_FALSE(c.evictOldest(true));
}

TEST(LruCache, ARefusedInsertEvictsNothingAndKeptEntriesGoLast) {
  std::vector<std::uint64_t> evicted;
  fv::LruCache<int> c(100, [&](std::uint64_t k, int&) { evicted.push_back(k); });
  c.beginFrame();
  c.put(1, std::make_shared<int>(0), 30);
  c.put(2, std::make_shared<int>(0), 30);
  c.beginFrame();
  c.beginFrame();  // 1 and 2 are no longer protected
  c.put(3, std::make_shared<int>(0), 30);
  // 80 bytes would need 3 to go as well: refused, and 1 and 2 stay.
  EXPECT_FALSE(c.put(4, std::make_shared<int>(0), 80));
  EXPECT_TRUE(evicted.empty());
  EXPECT_TRUE(c.contains(1) && c.contains(2) && c.contains(3));
  EXPECT_EQ(c.roomBytes(), 70u);
  // Replacing an entry frees its own bytes first (the old value is reported evicted).
  EXPECT_TRUE(c.put(3, std::make_shared<int>(1), 40));
  EXPECT_EQ(c.bytes(), 100u);
  EXPECT_EQ(evicted, std::vector<std::uint64_t>{3});
  // A budget lowered under the protected entries takes them least recently used
  // first, and the kept one (a tree's root) last.
  c.put(5, std::make_shared<int>(0), 10);  // evicts 1: 2 and 3 and 5 left
  EXPECT_TRUE(c.touch(2, true));
  evicted.clear();
  c.setBudget(35);
  EXPECT_EQ(evicted, (std::vector<std::uint64_t>{3, 5}));
  EXPECT_TRUE(c.contains(2));
  EXPECT_EQ(c.bytes(), 30u);
  c.setBudget(20);  // hard: the kept entry goes too when nothing else is left
  EXPECT_EQ(c.bytes(), 0u);
}

TEST(LruCache, BudgetHoldsUnderRandomMultiThreadedAccess) {
  fv::LruCache<std::vector<char>> c(64 * 1024);
  std::atomic<bool> overBudget{false};
  std::atomic<std::uint64_t> ops{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 6; ++t)
    threads.emplace_back([&, t] {
      fv::Rng r(t + 1);
      for (int i = 0; i < 20000; ++i) {
        const std::uint64_t key = r.below(500);
        switch (r.below(4)) {
          case 0:
          case 1: {
            const std::uint64_t bytes = 1 + r.below(4096);
            c.put(key, std::make_shared<std::vector<char>>(bytes), bytes);
            break;
          }
          case 2:
            if (auto v = c.get(key)) (void)v->size();
            break;
          default:
            if (r.below(50) == 0) c.setBudget(16 * 1024 + r.below(64 * 1024));
            else if (r.below(20) == 0) c.beginFrame();
            else if (r.below(20) == 0) c.makeRoom(r.below(8192), r.below(2) == 0);
            else c.erase(key);
        }
        const auto [bytes, budget] = c.usage();
        if (bytes > budget) overBudget = true;
        ++ops;
      }
    });
  std::thread watcher([&] {
    while (ops < 6 * 20000) {
      const auto [bytes, budget] = c.usage();
      if (bytes > budget) overBudget = true;  // a hard limit, at every instant
    }
  });
  for (auto& t : threads) t.join();
  watcher.join();
  EXPECT_FALSE(overBudget);
  EXPECT_LE(c.bytes(), c.budget());
}
