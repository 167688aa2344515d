#pragma once
// Node payloads in RAM for the renderer: the RAM cache (hard byte budget, LRU)
// fed by the asynchronous fetch queue. A node whose payload fails its checks is
// logged once and marked bad: it is never asked for again, and the refiner draws
// its parent instead.

#include <fv/cache/LruCache.h>
#include <fv/io/FetchQueue.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <unordered_map>
#include <unordered_set>

namespace fv {

struct NodeStoreOptions {
  std::uint64_t ramBudgetBytes = 1024ull << 20;
  int ioWorkers = 2;
};

struct NodeStoreFrameStats {
  // noRoom: arrivals thrown away because the nodes of the last two frames filled the
  // RAM cache (LruCache.h: they are protected).
  std::uint64_t arrived = 0, failed = 0, bytesArrived = 0, noRoom = 0;
  FetchIssueStats issued;
};

class NodeStore {
 public:
  using Log = std::function<void(const std::string&)>;
  explicit NodeStore(const NodeStoreOptions& options = {}, Log log = {});

  // Start of frame: starts the RAM cache's frame (LruCache::beginFrame) and moves
  // completed fetches into it.
  NodeStoreFrameStats collect();
  // The node's data if in RAM (counts a hit or a miss).
  std::shared_ptr<NodeData> get(const Forest& forest, std::uint32_t tree, std::uint32_t node);
  bool contains(const Forest& forest, std::uint32_t tree, std::uint32_t node) const;
  bool bad(const Forest& forest, std::uint32_t tree, std::uint32_t node) const;
  void request(const std::shared_ptr<Forest>& forest, std::uint32_t tree, std::uint32_t node, float priority);
  // End of frame: issues this frame's requests within `budgetBytes` of in-flight
  // data, and within what the RAM cache has room for: with `evict`, what it could
  // make by evicting nodes the last two frames did not use; without, its free bytes
  // only (a read would push out an earlier one that cannot be drawn yet either).
  FetchIssueStats issue(std::uint64_t budgetBytes, bool evict = true);

  LruCache<NodeData>& ram() { return mRam; }
  FetchQueue& fetch() { return mFetch; }
  std::uint64_t badCount() const { return mBad.size(); }
  // Nodes waiting to be asked for again after a server failed to deliver them.
  std::uint64_t retryCount() const { return mRetry.size(); }
  // wallSeconds() when the first node a server failed may be asked for again; +inf when none waits.
  double nextRetrySeconds() const;

 private:
  LruCache<NodeData> mRam;
  FetchQueue mFetch;
  std::unordered_set<std::uint64_t> mBad;
  // Nodes a server did not deliver (FetchResult::retry): not asked for again before
  // `at` (seconds, wallSeconds), each failure doubling the wait up to a minute.
  struct Retry {
    double at = 0.0;
    int failures = 0;
  };
  std::unordered_map<std::uint64_t, Retry> mRetry;
  std::unordered_set<std::uint64_t> mFailingForests;  // by nodeKey's forest bits: logged, no read since succeeded
  // Nodes skipped, by forest and reason (the message with its numbers taken out): a
  // server refusing every range (403, 416) said so for each of thousands of nodes.
  std::unordered_map<std::string, std::uint32_t> mSkipReasons;
  // Nodes larger than the whole RAM budget, with their size: not asked for again
  // until the budget grows past it (each arrival would be thrown away).
  std::unordered_map<std::uint64_t, std::uint64_t> mTooLarge;
  Log mLog;
  void tooLarge(std::uint64_t key, std::uint64_t bytes);  // remembered, and logged once
};

}  // namespace fv
