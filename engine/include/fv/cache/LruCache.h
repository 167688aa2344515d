#pragma once
// A byte-budgeted LRU map, safe from any thread: the RAM cache of node payloads and
// (values being GL buffers) the GPU cache. The budget is a hard limit: an insert
// evicts least-recently-used entries until the new one fits, and one larger than
// the whole budget is refused. Values are shared_ptr so an entry evicted while a
// frame still uses it stays alive until that use ends. The budget can change while
// running; lowering it evicts at once, protected entries too (below).
//
// Frames: once beginFrame() has been called, an entry used (got, put or touched) in
// the current frame or the one before is protected: it is never evicted to make
// room, and an insert that would need it is refused instead, before anything is
// evicted. Without that, a cache smaller than what the view wants thrashed: a burst
// of arrivals pushed out the cut being drawn, first its least recently touched
// nodes, the roots the refinement starts from, and the next frame drew nothing at
// all (an isosurface 10M with a 64 MB RAM cache: 3 blank frames in 60). Refused, an
// arrival leaves the cut where it is, one level coarser there, and roomBytes() lets
// the fetches stop asking for what cannot be kept.
//
// When protected entries must go after all — a budget lowered under them (hard),
// or room forced for a node a frame has promised to draw — they go least recently
// used first, but never an entry marked `keep` (a tree's root: touch(key, true))
// before every other, and for forced room never one whose value is held elsewhere
// (a node queued for drawing: evicting it would free nothing until the frame ends).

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

  // Marks the entry used now, without counting a hit; with `keep` it is also the
  // last to go when protected entries must (above). False when absent.
  bool touch(std::uint64_t key, bool keep = false) {
    std::lock_guard<std::mutex> lock(mMutex);
    const auto it = mMap.find(key);
    if (it == mMap.end()) return false;
    mOrder.splice(mOrder.begin(), mOrder, it->second);
    it->second->used = mFrame;
    it->second->keep |= keep;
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
      fits = evictDownToLocked(mBudget - bytes, Reach::Unprotected, evicted);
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

  // Evicts least recently used entries until `bytes` more would fit; false, having
  // evicted nothing, when they cannot: larger than the budget, or only protected
  // entries could make room (with `evenProtected`, for a node a frame has promised
  // to draw: only kept ones or ones held elsewhere).
  bool makeRoom(std::uint64_t bytes, bool evenProtected = false) {
    std::vector<Entry> evicted;
    bool fits = false;
    {
      std::lock_guard<std::mutex> lock(mMutex);
      fits = bytes <= mBudget &&
             evictDownToLocked(mBudget - bytes, evenProtected ? Reach::Idle : Reach::Unprotected, evicted);
      if (!fits && bytes <= mBudget) ++mStats.noRoom;
    }
    release(evicted);
    return fits;
  }

  // Bytes an insert could have now: the free budget and the unprotected entries,
  // counted only up to `enough` (a full cache is mostly unprotected entries: the
  // fetches ask once a frame how much of their budget fits, not the whole tail).
  std::uint64_t roomBytes(std::uint64_t enough = UINT64_MAX) const {
    std::lock_guard<std::mutex> lock(mMutex);
    std::uint64_t room = mBudget > mBytes ? mBudget - mBytes : 0;
    // Most recently used first, so the unprotected entries are the list's tail.
    for (auto it = mOrder.rbegin(); it != mOrder.rend() && room < enough && !protectedLocked(*it); ++it) room += it->bytes;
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

  // Evicts the least recently used entry that may go (as for makeRoom); false when
  // there is none.
  bool evictOldest(bool evenProtected = false) {
    std::vector<Entry> evicted;
    {
      std::lock_guard<std::mutex> lock(mMutex);
      const Reach reach = evenProtected ? Reach::Idle : Reach::Unprotected;
      const auto it = std::find_if(mOrder.rbegin(), mOrder.rend(), [&](const Entry& e) { return mayEvict(e, reach); });
      if (it == mOrder.rend()) return false;
      evictLocked(std::next(it).base(), evicted);
    }
    release(evicted);
    return true;
  }

  void setBudget(std::uint64_t bytes) {
    std::vector<Entry> evicted;
    {
      std::lock_guard<std::mutex> lock(mMutex);
      mBudget = bytes;
      evictDownToLocked(mBudget, Reach::All, evicted);
    }
    release(evicted);
  }

  // Evicts everything; the budget stays.
  void clear() {
    std::vector<Entry> evicted;
    {
      std::lock_guard<std::mutex> lock(mMutex);
      evictDownToLocked(0, Reach::All, evicted);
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
    std::uint64_t used = 0;  // the frame of its last get, put or touch
    bool keep = false;       // the last to go when protected entries must (touch)
  };

  bool protectedLocked(const Entry& e) const { return mFrame != 0 && e.used + 1 >= mFrame; }

  // What may be evicted: unprotected entries only (room for an insert); also
  // protected ones neither kept nor held elsewhere (forced room); anything (a hard
  // budget), kept entries last.
  enum class Reach { Unprotected, Idle, All };
  bool mayEvict(const Entry& e, Reach reach) const {
    if (!protectedLocked(e)) return true;
    return reach == Reach::All || (reach == Reach::Idle && !e.keep && e.value.use_count() <= 1);
  }

  // Moves an entry out; the caller holds the lock.
  void evictLocked(typename std::list<Entry>::iterator it, std::vector<Entry>& evicted) {
    mBytes -= it->bytes;
    mMap.erase(it->key);
    evicted.push_back(std::move(*it));
    mOrder.erase(it);
    ++mStats.evictions;
  }
  // Evicts what `reach` allows, least recently used first, until at most `target`
  // bytes are left; with Reach::All kept entries go last. False, having evicted
  // nothing, when `target` cannot be reached.
  bool evictDownToLocked(std::uint64_t target, Reach reach, std::vector<Entry>& evicted) {
    if (mBytes <= target) return true;
    if (reach != Reach::All) {  // first see whether it can be done (entries held elsewhere stay)
      std::uint64_t freed = 0;
      for (auto it = mOrder.rbegin(); it != mOrder.rend() && mBytes - freed > target; ++it) {
        if (mayEvict(*it, reach)) freed += it->bytes;
        else if (reach == Reach::Unprotected) break;  // the unprotected entries are the list's tail
      }
      if (mBytes - freed > target) return false;
    }
    for (const bool kept : {false, true}) {
      if (kept && reach != Reach::All) break;
      // Back to front; erasing the entry before `it` leaves `it` valid.
      for (auto it = mOrder.end(); it != mOrder.begin() && mBytes > target;) {
        const auto e = std::prev(it);
        const bool go = reach == Reach::All ? e->keep == kept : mayEvict(*e, reach);
        if (go) evictLocked(e, evicted);
        else it = e;
      }
    }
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
