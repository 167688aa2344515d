#pragma once
// A byte-budgeted LRU map, safe from any thread: the RAM cache of node payloads and
// (values being GL buffers) the GPU cache. The budget is a hard limit: an insert
// evicts least-recently-used entries until the new one fits, and one larger than
// the whole budget is refused. Values are shared_ptr so an entry evicted while a
// frame still uses it stays alive until that use ends. The budget can change while
// running; lowering it evicts at once.

#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <utility>
#include <vector>

namespace fv {

struct CacheStats {
  std::uint64_t hits = 0, misses = 0, evictions = 0, refused = 0;
  double hitRate() const { return hits + misses ? double(hits) / double(hits + misses) : 1.0; }
};

template <class V>
class LruCache {
 public:
  using Evict = std::function<void(std::uint64_t key, V& value)>;

  explicit LruCache(std::uint64_t budgetBytes, Evict onEvict = {}) : mBudget(budgetBytes), mOnEvict(std::move(onEvict)) {}
  ~LruCache() { clear(); }
  LruCache(const LruCache&) = delete;
  LruCache& operator=(const LruCache&) = delete;

  // The value, now most recently used; nullptr on a miss. Counts a hit or a miss.
  std::shared_ptr<V> get(std::uint64_t key) {
    std::lock_guard<std::mutex> lock(mMutex);
    const auto it = mMap.find(key);
    if (it == mMap.end()) {
      ++mStats.misses;
      return nullptr;
    }
    ++mStats.hits;
    mOrder.splice(mOrder.begin(), mOrder, it->second);
    return it->second->value;
  }

  // Presence only: no statistics, no reordering.
  bool contains(std::uint64_t key) const {
    std::lock_guard<std::mutex> lock(mMutex);
    return mMap.count(key) != 0;
  }

  // Inserts or replaces; false when `bytes` exceeds the whole budget.
  bool put(std::uint64_t key, std::shared_ptr<V> value, std::uint64_t bytes) {
    std::vector<Entry> evicted;
    {
      std::lock_guard<std::mutex> lock(mMutex);
      if (bytes > mBudget) {
        ++mStats.refused;
        return false;
      }
      const auto it = mMap.find(key);
      if (it != mMap.end()) {
        mBytes -= it->second->bytes;
        evicted.push_back(std::move(*it->second));
        mOrder.erase(it->second);
        mMap.erase(it);
      }
      shrinkLocked(mBudget - bytes, evicted);
      mOrder.push_front(Entry{key, std::move(value), bytes});
      mMap.emplace(key, mOrder.begin());
      mBytes += bytes;
    }
    release(evicted);
    return true;
  }

  void erase(std::uint64_t key) {
    std::vector<Entry> evicted;
    {
      std::lock_guard<std::mutex> lock(mMutex);
      const auto it = mMap.find(key);
      if (it == mMap.end()) return;
      mBytes -= it->second->bytes;
      evicted.push_back(std::move(*it->second));
      mOrder.erase(it->second);
      mMap.erase(it);
    }
    release(evicted);
  }

  // Evicts the least recently used entry; false when empty.
  bool evictOldest() {
    std::vector<Entry> evicted;
    {
      std::lock_guard<std::mutex> lock(mMutex);
      if (mOrder.empty()) return false;
      evictBackLocked(evicted);
    }
    release(evicted);
    return true;
  }

  void setBudget(std::uint64_t bytes) {
    std::vector<Entry> evicted;
    {
      std::lock_guard<std::mutex> lock(mMutex);
      mBudget = bytes;
      shrinkLocked(mBudget, evicted);
    }
    release(evicted);
  }

  // Evicts everything; the budget stays.
  void clear() {
    std::vector<Entry> evicted;
    {
      std::lock_guard<std::mutex> lock(mMutex);
      shrinkLocked(0, evicted);
    }
    release(evicted);
  }

  std::uint64_t budget() const {
    std::lock_guard<std::mutex> lock(mMutex);
    return mBudget;
  }
  std::uint64_t bytes() const {
    std::lock_guard<std::mutex> lock(mMutex);
    return mBytes;
  }
  // Bytes used and budget, read together.
  std::pair<std::uint64_t, std::uint64_t> usage() const {
    std::lock_guard<std::mutex> lock(mMutex);
    return {mBytes, mBudget};
  }
  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mMutex);
    return mMap.size();
  }
  CacheStats stats() const {
    std::lock_guard<std::mutex> lock(mMutex);
    return mStats;
  }
  // Returns the statistics since the last call and starts counting afresh.
  CacheStats takeStats() {
    std::lock_guard<std::mutex> lock(mMutex);
    const CacheStats s = mStats;
    mStats = CacheStats{};
    return s;
  }

 private:
  struct Entry {
    std::uint64_t key;
    std::shared_ptr<V> value;
    std::uint64_t bytes;
  };

  // Moves the least recently used entry out; the caller holds the lock.
  void evictBackLocked(std::vector<Entry>& evicted) {
    Entry& e = mOrder.back();
    mBytes -= e.bytes;
    mMap.erase(e.key);
    evicted.push_back(std::move(e));
    mOrder.pop_back();
    ++mStats.evictions;
  }

  void shrinkLocked(std::uint64_t target, std::vector<Entry>& evicted) {
    while (mBytes > target && !mOrder.empty()) evictBackLocked(evicted);
  }
  // Eviction callbacks run outside the lock (they may call back into the cache).
  void release(std::vector<Entry>& evicted) {
    if (mOnEvict)
      for (Entry& e : evicted)
        if (e.value) mOnEvict(e.key, *e.value);
  }

  mutable std::mutex mMutex;
  std::uint64_t mBudget;
  std::uint64_t mBytes = 0;
  std::list<Entry> mOrder;  // most recently used first
  std::unordered_map<std::uint64_t, typename std::list<Entry>::iterator> mMap;
  CacheStats mStats;
  Evict mOnEvict;
};

// Cache key of a node: forest id (16 bits), tree (16 bits), node (32 bits).
inline std::uint64_t nodeKey(std::uint32_t forest, std::uint32_t tree, std::uint32_t node) {
  return (std::uint64_t(forest & 0xFFFFu) << 48) | (std::uint64_t(tree & 0xFFFFu) << 32) | node;
}

}  // namespace fv
