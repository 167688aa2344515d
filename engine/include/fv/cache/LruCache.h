#pragma once
// A byte-budgeted LRU map, safe from any thread: the RAM cache of node payloads and
// (values being GL buffers) the GPU cache. The budget is a hard limit: an insert
// evicts least-recently-used entries until the new one fits, and one larger than
// the whole budget is refused. Values are shared_ptr so an entry evicted while a
// frame still uses it stays alive until that use ends. The budget can change while
// running; lowering it evicts at once, protected entries too (below).
//
// Frames: once beginFrame() has been called, an entry used (got or put) in the
// current frame or the one before is protected: it is never evicted to make room,
// and an insert that would need it is refused instead. Without that, a cache smaller
// than what the view wants thrashed: a burst of arrivals pushed out the cut being
// drawn, first its least recently touched nodes, the roots the refinement starts
// from, and the next frame drew nothing at all (an isosurface 10M with a 64 MB RAM
// cache: 3 blank frames in 60). Refused, an arrival leaves the cut where it is, one
// level coarser there, and roomBytes() lets the fetches stop asking for what cannot
// be kept.

#include <algorithm>
#include <cstdint>
#include <functional>
#include <iterator>
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <utility>
#include <vector>

namespace fv {

struct CacheStats {
  // refused: larger than the whole budget; noRoom: only protected entries to evict.
  std::uint64_t hits = 0, misses = 0, evictions = 0, refused = 0, noRoom = 0;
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
    it->second->used = mFrame;
    return it->second->value;
  }

  // Starts a frame: what the last two frames used is protected (above).
  void beginFrame() {
    std::lock_guard<std::mutex> lock(mMutex);
    ++mFrame;
  }

  // Marks the entry used now, without counting a hit; false when absent.
  bool touch(std::uint64_t key) {
    std::lock_guard<std::mutex> lock(mMutex);
    const auto it = mMap.find(key);
    if (it == mMap.end()) return false;
    mOrder.splice(mOrder.begin(), mOrder, it->second);
    it->second->used = mFrame;
    return true;
  }

  // Presence only: no statistics, no reordering.
  bool contains(std::uint64_t key) const {
    std::lock_guard<std::mutex> lock(mMutex);
    return mMap.count(key) != 0;
  }

  // Inserts or replaces; false when `bytes` exceeds the whole budget (stats'
  // `refused`) or only protected entries could make room (`noRoom`; a replaced
  // value is gone then too).
  bool put(std::uint64_t key, std::shared_ptr<V> value, std::uint64_t bytes) {
    std::vector<Entry> evicted;
    bool fits = false;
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
      fits = makeRoomLocked(mBudget - bytes, false, evicted);
      if (fits) {
        mOrder.push_front(Entry{key, std::move(value), bytes, mFrame});
        mMap.emplace(key, mOrder.begin());
        mBytes += bytes;
      } else {
        ++mStats.noRoom;
      }
    }
    release(evicted);
    return fits;
  }

  // Evicts least recently used entries until `bytes` more would fit; false when
  // they cannot: larger than the budget, or the rest is protected (unless
  // `evenProtected`: for a node a frame has promised to draw; the protected go most
  // recently used first, and stay alive through their shared_ptr while the frame
  // still draws them).
  bool makeRoom(std::uint64_t bytes, bool evenProtected = false) {
    std::vector<Entry> evicted;
    bool fits = false;
    {
      std::lock_guard<std::mutex> lock(mMutex);
      fits = bytes <= mBudget && makeRoomLocked(mBudget - bytes, evenProtected, evicted);
      if (!fits && bytes <= mBudget) ++mStats.noRoom;
    }
    release(evicted);
    return fits;
  }

  // Bytes an insert could have now: the free budget and the unprotected entries.
  std::uint64_t roomBytes() const {
    std::lock_guard<std::mutex> lock(mMutex);
    std::uint64_t room = mBudget > mBytes ? mBudget - mBytes : 0;
    // Most recently used first, so the unprotected entries are the list's tail.
    for (auto it = mOrder.rbegin(); it != mOrder.rend() && !protectedLocked(*it); ++it) room += it->bytes;
    return std::min(room, mBudget);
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

  // Evicts the least recently used entry; false when empty or when it is
  // protected, unless `evenProtected`: then the most recently used protected one
  // goes (as in makeRoom).
  bool evictOldest(bool evenProtected = false) {
    std::vector<Entry> evicted;
    {
      std::lock_guard<std::mutex> lock(mMutex);
      if (mOrder.empty()) return false;
      if (!protectedLocked(mOrder.back())) evictBackLocked(evicted);
      else if (evenProtected) evictFrontLocked(evicted);
      else return false;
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
    std::uint64_t used = 0;  // the frame of its last get or put
  };

  bool protectedLocked(const Entry& e) const { return mFrame != 0 && e.used + 1 >= mFrame; }

  // Moves an entry out; the caller holds the lock.
  void evictLocked(typename std::list<Entry>::iterator it, std::vector<Entry>& evicted) {
    mBytes -= it->bytes;
    mMap.erase(it->key);
    evicted.push_back(std::move(*it));
    mOrder.erase(it);
    ++mStats.evictions;
  }
  void evictBackLocked(std::vector<Entry>& evicted) { evictLocked(std::prev(mOrder.end()), evicted); }  // least recently used
  void evictFrontLocked(std::vector<Entry>& evicted) { evictLocked(mOrder.begin(), evicted); }         // most recently used

  // Down to `target` whatever it takes: the unprotected entries least recently used
  // first, then the protected ones most recently used first. Within a frame the
  // refinement touches the roots first and the finest nodes last, so a budget cut
  // under the cut itself takes its finest nodes and keeps the coarse ones every
  // frame starts from (least recently used first would take the roots first).
  void shrinkLocked(std::uint64_t target, std::vector<Entry>& evicted) {
    makeRoomLocked(target, false, evicted);
    while (mBytes > target && !mOrder.empty()) evictFrontLocked(evicted);
  }
  // Room for an insert: stops at the first protected entry (the list's order is the
  // entries' order of use, so every entry before it is protected too), unless
  // `evenProtected`, when the protected go as in shrinkLocked.
  bool makeRoomLocked(std::uint64_t target, bool evenProtected, std::vector<Entry>& evicted) {
    while (mBytes > target && !mOrder.empty() && !protectedLocked(mOrder.back())) evictBackLocked(evicted);
    if (evenProtected)
      while (mBytes > target && !mOrder.empty()) evictFrontLocked(evicted);
    return mBytes <= target;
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
  std::uint64_t mFrame = 0;  // beginFrame() calls; 0: nothing is protected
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
