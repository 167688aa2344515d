#include "SmallForest.h"

#include <fv/build/ForestBuilder.h>
#include <fv/cache/NodeStore.h>
#include <fv/format/PayloadCodec.h>
#include <fv/io/FetchQueue.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <set>
#include <thread>

namespace {

const fv::test::ScratchDir& forestDir() { return fv::test::smallForestDir(); }

std::vector<fv::FetchResult> waitFor(fv::FetchQueue& q, std::size_t n) {
  std::vector<fv::FetchResult> all;
  for (int i = 0; i < 2000 && all.size() < n; ++i) {
    auto got = q.drain();
    all.insert(all.end(), std::make_move_iterator(got.begin()), std::make_move_iterator(got.end()));
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return all;
}

}  // namespace

TEST(FetchQueue, FetchesCheckedPayloadsAsynchronously) {
  auto forest = fv::Forest::openLocal((forestDir() / "s.fvf").string());
  fv::FetchQueue q(2);
  const auto& nodes = forest->trees()[0].nodes;
  for (std::uint32_t n = 0; n < nodes.size(); ++n) q.request(forest, 0, n, float(n));
  const auto s = q.issue(1ull << 30);
  EXPECT_EQ(s.issued, nodes.size());
  const auto done = waitFor(q, nodes.size());
  ASSERT_EQ(done.size(), nodes.size());
  for (const auto& r : done) {
    ASSERT_TRUE(r.data) << r.error;
    EXPECT_EQ(r.data->payload.size(), fv::rawPayloadBytes(nodes[r.data->node]));  // unpacked
  }
  EXPECT_EQ(q.inFlight(), 0u);
  EXPECT_GT(q.bandwidth(), 0.0);
}

// A frame that collected before a read finished must still see it pending at its
// end, or it takes the stream for done (the headless run's wait for a first view).
TEST(FetchQueue, AFinishedReadIsPendingUntilDrained) {
  auto forest = fv::Forest::openLocal((forestDir() / "s.fvf").string());
  fv::FetchQueue q(1);
  q.request(forest, 0, 0, 1.0f);
  ASSERT_EQ(q.issue(1ull << 30).issued, 1u);
  // The worker frees the read's bytes when it publishes the result.
  fv::test::waitUntil([&] { return q.inFlightBytes() == 0; }, 10.0);
  ASSERT_EQ(q.inFlightBytes(), 0u);
  EXPECT_EQ(q.inFlight(), 1u);
  EXPECT_EQ(q.drain().size(), 1u);
  EXPECT_EQ(q.inFlight(), 0u);
}

TEST(FetchQueue, TheBudgetIsWhatEveryWorkerGetsThroughInTheTimeGiven) {
  auto forest = fv::Forest::openLocal((forestDir() / "s.fvf").string());
  fv::FetchQueue q(2);
  EXPECT_EQ(q.workers(), 2);
  // Before anything was read there is no rate: the caller's fallback.
  EXPECT_EQ(q.budgetFor(0.1, 12345), 12345u);
  const auto& nodes = forest->trees()[0].nodes;
  for (std::uint32_t n = 0; n < nodes.size(); ++n) q.request(forest, 0, n, 1.0f);
  q.issue(1ull << 30);
  ASSERT_EQ(waitFor(q, nodes.size()).size(), nodes.size());
  // Both workers at the measured rate, for as long as asked: a 300 ms frame may
  // issue ten times what a 30 ms one does (the frame driver's slow-frame case).
  const double perWorker = q.bandwidth();
  EXPECT_NEAR(double(q.budgetFor(0.3)), 2.0 * perWorker * 0.3, 2.0);
  EXPECT_NEAR(double(q.budgetFor(0.3)), 10.0 * double(q.budgetFor(0.03)), 20.0);
  EXPECT_EQ(q.budgetFor(0.0), 0u);
}

TEST(FetchQueue, BudgetIssuesHighestPriorityFirstAndForgetsTheRest) {
  auto forest = fv::Forest::openLocal((forestDir() / "s.fvf").string());
  fv::FetchQueue q(1);
  const auto& nodes = forest->trees()[0].nodes;
  ASSERT_GE(nodes.size(), 5u);
  for (std::uint32_t n = 0; n < 5; ++n) q.request(forest, 0, n, float(n));
  q.request(forest, 0, 1, 100.0f);  // asked again, more urgently
  const std::uint64_t budget = nodes[1].payloadBytes + nodes[4].payloadBytes;
  const auto s = q.issue(budget);
  EXPECT_EQ(s.requested, 5u);
  EXPECT_EQ(s.issued, 2u);
  EXPECT_EQ(s.dropped, 3u);
  const auto done = waitFor(q, 2);
  std::set<std::uint32_t> got;
  for (const auto& r : done) got.insert(r.data->node);
  EXPECT_EQ(got, (std::set<std::uint32_t>{1, 4}));
  // Forgotten requests are not issued later unless asked again.
  EXPECT_EQ(q.issue(1ull << 30).issued, 0u);
}

// The room (the RAM cache's, in payloads as they are held) bounds what is issued
// where the budget (in payloads as read) would let more through, and also the one
// request that goes whatever its size: a compressed payload is held larger than it is
// read, and one that arrives without room is thrown away.
TEST(FetchQueue, TheRoomBoundsWhatIsHeldNotWhatIsRead) {
  auto forest = fv::Forest::openLocal((forestDir() / "s.fvf").string());
  fv::FetchQueue q(1);
  const auto& nodes = forest->trees()[0].nodes;
  ASSERT_GE(nodes.size(), 5u);
  for (std::uint32_t n = 0; n < 5; ++n) ASSERT_TRUE(nodes[n].flags & fv::kNodeZstd) << n;
  for (std::uint32_t n = 0; n < 5; ++n) q.request(forest, 0, n, float(n));
  const std::uint64_t room = fv::rawPayloadBytes(nodes[4]) + fv::rawPayloadBytes(nodes[3]);
  const auto s = q.issue(1ull << 30, false, room);
  EXPECT_EQ(s.issued, 2u);
  std::set<std::uint32_t> got;
  for (const auto& r : waitFor(q, 2)) got.insert(r.data->node);
  EXPECT_EQ(got, (std::set<std::uint32_t>{3, 4}));
  // Nothing in flight: the first still needs its raw bytes of room, though its stored
  // ones would fit.
  q.request(forest, 0, 2, 1.0f);
  ASSERT_LT(nodes[2].payloadBytes, fv::rawPayloadBytes(nodes[2]) - 1);
  EXPECT_EQ(q.issue(1ull << 30, false, fv::rawPayloadBytes(nodes[2]) - 1).issued, 0u);
  q.request(forest, 0, 2, 1.0f);
  EXPECT_EQ(q.issue(1ull << 30, false, fv::rawPayloadBytes(nodes[2])).issued, 1u);
  EXPECT_EQ(waitFor(q, 1).size(), 1u);
}

TEST(NodeStore, ACorruptPayloadIsLoggedOnceAndNeverAskedForAgain) {
  fv::test::ScratchDir d;
  std::filesystem::copy(forestDir() / "s.fvf", d / "c.fvf");
  auto forest0 = fv::Forest::openLocal((d / "c.fvf").string());
  const auto& r = forest0->trees()[0].nodes[1];
  std::string dat = fv::test::readFile(d / "c.fvf" / "tree-0.dat");
  dat[r.payloadOffset + r.payloadBytes / 2] ^= 0x55;
  fv::test::writeFile(d / "c.fvf" / "tree-0.dat", dat);
  auto forest = fv::Forest::openLocal((d / "c.fvf").string());  // the index is fine: loads
  std::vector<std::string> log;
  fv::NodeStore store({}, [&](const std::string& m) { log.push_back(m); });
  store.request(forest, 0, 1, 1.0f);
  store.request(forest, 0, 0, 1.0f);
  store.issue(1ull << 30);
  for (int i = 0; i < 1000 && !(store.contains(*forest, 0, 0) && store.bad(*forest, 0, 1)); ++i) {
    store.collect();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_TRUE(store.contains(*forest, 0, 0));
  EXPECT_TRUE(store.bad(*forest, 0, 1));
  ASSERT_EQ(log.size(), 1u);
  EXPECT_NE(log[0].find("node 1"), std::string::npos) << log[0];
  EXPECT_NE(log[0].find("checksum"), std::string::npos) << log[0];
  store.request(forest, 0, 1, 5.0f);
  EXPECT_EQ(store.issue(1ull << 30).issued, 0u);
}

// A node larger than the whole RAM budget is thrown away on arrival; asked for
// again every frame it was read again every frame. Now it is logged once and not
// asked for until the budget grows past it.
TEST(NodeStore, ANodeLargerThanTheRamBudgetIsNotFetchedAgainUntilTheBudgetGrows) {
  auto forest = fv::Forest::openLocal((forestDir() / "s.fvf").string());
  std::vector<std::string> log;
  fv::NodeStoreOptions o;
  o.ramBudgetBytes = 64;  // smaller than any node
  fv::NodeStore store(o, [&](const std::string& m) { log.push_back(m); });
  // The index says how large the node is: it is not read at all, and said once.
  store.request(forest, 0, 0, 1.0f);
  EXPECT_EQ(store.issue(1ull << 30).issued, 0u);
  ASSERT_EQ(log.size(), 1u);
  EXPECT_NE(log[0].find("larger than the RAM cache"), std::string::npos) << log[0];
  EXPECT_FALSE(store.contains(*forest, 0, 0));
  store.request(forest, 0, 0, 1.0f);
  EXPECT_EQ(store.issue(1ull << 30).issued, 0u);
  EXPECT_EQ(log.size(), 1u);
  store.ram().setBudget(1ull << 30);
  store.request(forest, 0, 0, 1.0f);
  EXPECT_EQ(store.issue(1ull << 30).issued, 1u);
}
