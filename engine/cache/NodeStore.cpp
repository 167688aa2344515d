#include <fv/cache/NodeStore.h>

#include <fv/core/ProcessStats.h>
#include <fv/format/PayloadCodec.h>
#include <fv/format/PayloadCompression.h>

#include <algorithm>
#include <cctype>
#include <cmath>

namespace fv {
namespace {
constexpr std::uint32_t kNamedSkips = 5;
}  // namespace

NodeStore::NodeStore(const NodeStoreOptions& o, Log log)
    : mRam(o.ramBudgetBytes), mFetch(o.ioWorkers), mLog(std::move(log)) {}

NodeStoreFrameStats NodeStore::collect() {
  NodeStoreFrameStats s;
  mRam.beginFrame();
  for (FetchResult& r : mFetch.drain()) {
    if (!r.data) {
      ++s.failed;
      if (r.retry) {
        // Its parent is drawn meanwhile. Logged once per forest until one of its
        // reads succeeds again: a server gone fails every node the view asks for.
        Retry& t = mRetry[r.key];
        t.at = wallSeconds() + std::min(60.0, std::ldexp(1.0, t.failures++));
        if (mFailingForests.insert(r.key >> 48).second && mLog)
          mLog("a node could not be read, asking again later (and for this forest's others, not said again): " + r.error);
      } else if (mBad.insert(r.key).second && mLog) {
        // The first few nodes of a forest skipped for one reason are named (local
        // damage is a node or two); past that, once, that more are.
        // (Offsets and node numbers out; an HTTP status stays: 401 is not 403.)
        std::string reason = std::to_string(r.key >> 48) + ":";
        for (std::size_t i = 0; i < r.error.size(); ++i) {
          const bool status = i >= 5 && r.error.compare(i - 5, 5, "HTTP ") == 0;
          for (; status && i < r.error.size() && std::isdigit(static_cast<unsigned char>(r.error[i])); ++i) reason += r.error[i];
          if (i < r.error.size() && !std::isdigit(static_cast<unsigned char>(r.error[i]))) reason += r.error[i];
        }
        const std::uint32_t seen = mSkipReasons[reason]++;
        if (seen < kNamedSkips) mLog("skipping a node: " + r.error);
        else if (seen == kNamedSkips) mLog("skipping more nodes of this forest for the same reason, not said again: " + r.error);
      }
      continue;
    }
    mRetry.erase(r.key);
    mFailingForests.erase(r.key >> 48);
    ++s.arrived;
    s.bytesArrived += r.data->readBytes;
    const std::uint64_t bytes = r.data->bytes();
    if (bytes > mRam.budget()) {
      tooLarge(r.key, bytes);
    } else if (!mRam.put(r.key, std::move(r.data), bytes)) {
      ++s.noRoom;  // the last two frames' nodes fill the cache: the cut stays as it is here
    }
  }
  return s;
}

double NodeStore::nextRetrySeconds() const {
  double next = INFINITY;
  for (const auto& [key, r] : mRetry) next = std::min(next, r.at);
  return next;
}

FetchIssueStats NodeStore::issue(std::uint64_t budgetBytes, bool evict) {
  // No more in flight than the cache could keep: what arrives without room is
  // thrown away (LruCache.h). Where the room is what limits, strictly: the one
  // request let through whatever its size was read and thrown away every frame. The
  // budget counts payloads as read, the room as held (decompressed, up to
  // kMaxCompressionRatio times more: counted that far).
  const std::uint64_t rawEnough = budgetBytes > UINT64_MAX / kMaxCompressionRatio ? UINT64_MAX : budgetBytes * kMaxCompressionRatio;
  const std::uint64_t room = evict ? mRam.roomBytes(rawEnough) : mRam.budget() - std::min(mRam.budget(), mRam.bytes());
  return mFetch.issue(budgetBytes, room < budgetBytes || !evict, room);
}

std::shared_ptr<NodeData> NodeStore::get(const Forest& forest, std::uint32_t tree, std::uint32_t node) {
  return mRam.get(nodeKey(forest.id(), tree, node));
}

bool NodeStore::contains(const Forest& forest, std::uint32_t tree, std::uint32_t node) const {
  return mRam.contains(nodeKey(forest.id(), tree, node));
}

bool NodeStore::bad(const Forest& forest, std::uint32_t tree, std::uint32_t node) const {
  return mBad.count(nodeKey(forest.id(), tree, node)) != 0;
}

void NodeStore::request(const std::shared_ptr<Forest>& forest, std::uint32_t tree, std::uint32_t node, float priority) {
  // In RAM already (only the upload budget held it back this frame), or known bad.
  if (bad(*forest, tree, node) || contains(*forest, tree, node)) return;
  const std::uint64_t key = nodeKey(forest->id(), tree, node);
  if (const auto it = mRetry.find(key); it != mRetry.end() && wallSeconds() < it->second.at) return;
  if (const auto it = mTooLarge.find(key); it != mTooLarge.end()) {
    if (it->second > mRam.budget()) return;
    mTooLarge.erase(it);
  }
  // Known from the index before any read (the fetch budget, capped at the room the
  // cache has, would never let it through to be found out).
  // Raw: a compressed payload is held decompressed.
  if (const std::uint64_t payload = rawPayloadBytes(forest->trees()[tree].nodes[node]); payload > mRam.budget()) {
    tooLarge(key, payload);
    return;
  }
  mFetch.request(forest, tree, node, priority);
}

void NodeStore::tooLarge(std::uint64_t key, std::uint64_t bytes) {
  if (mTooLarge.emplace(key, bytes).second && mLog)
    mLog("a node of " + std::to_string((bytes + (1 << 20) - 1) >> 20) + " MB is larger than the RAM cache (" +
         std::to_string(mRam.budget() >> 20) + " MB): its parent is drawn until the budget grows");
}

}  // namespace fv
