#include <fv/io/FetchQueue.h>

#include <fv/cache/LruCache.h>
#include <fv/core/ProcessStats.h>

#include <fv/format/LeafGrid.h>
#include <fv/format/PayloadCompression.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <thread>

#include <pthread.h>

namespace fv {

namespace {

// A list's mean edge length, in leaf-grid steps.
float meanEdge(const LeafView& list) {
  double edges = 0.0;
  for (std::uint32_t t = 0; t + 2 < list.indexCount; t += 3) {
    glm::dvec3 p[3];
    for (int c = 0; c < 3; ++c) p[c] = glm::dvec3(unpackLeafGrid(list.positions[list.index(t + c)]));
    edges += glm::length(p[1] - p[0]) + glm::length(p[2] - p[1]) + glm::length(p[0] - p[2]);
  }
  return list.indexCount ? static_cast<float>(edges / list.indexCount) : 0.0f;
}

// Every level's clusters, with first indices into the whole stream, and each coarser
// level's mean edge (for the renderer's choice of level).
void findLeafClusters(NodeData& d) {
  LeafView& v = d.leaf;
  for (std::uint32_t l = 0; l <= v.lodCount; ++l) {
    const LeafView level = v.level(static_cast<int>(l));
    std::vector<LeafCluster> k = leafClusters(level);
    for (LeafCluster& c : k) c.firstIndex += v.levelFirstIndex(static_cast<int>(l));
    d.clusters[l] = std::make_shared<const std::vector<LeafCluster>>(std::move(k));
    if (l) v.lodEdge[l - 1] = meanEdge(level);
  }
}

// The payload read into `d` and checked (size, CRC, layout, index range): "" or what
// is wrong, naming the file, tree and node.
// `readFailed`: the source could not deliver the bytes now but may later (a server's
// failure), as opposed to bytes that are wrong or a file that is not there.
std::string readChecked(const Forest& forest, std::uint32_t tree, std::uint32_t node, NodeData& d,
                        bool* readFailed = nullptr) {
  if (tree >= forest.trees().size() || node >= forest.trees()[tree].nodes.size()) return "no such node";
  const NodeRecord& rec = forest.trees()[tree].nodes[node];
  d.key = nodeKey(forest.id(), tree, node);
  d.tree = tree;
  d.node = node;
  const std::string& file = forest.manifest().trees[tree].datFile;
  std::string error;
  bool transient = false;
  if (!forest.source().read(file, rec.payloadOffset, rec.payloadBytes, d.payload, &error, &transient)) {
    if (readFailed) *readFailed = transient;
    return error + " (tree " + std::to_string(tree) + " node " + std::to_string(node) + ")";
  }
  d.readBytes = d.payload.size();
  std::string why = unpackPayload(rec, d.payload);  // decompressed here, on the worker
  if (why.empty())
    why = (rec.flags & kNodeLeaf) ? validateLeafPayload(rec, d.payload.data(), d.payload.size(), &d.leaf)
                                  : validateInnerPayload(rec, d.payload.data(), d.payload.size(), &d.inner);
  if (why.empty()) return "";
  return forest.source().location() + "/" + file + ": tree " + std::to_string(tree) + " node " + std::to_string(node) +
         ": " + why;
}

}  // namespace

std::string checkNode(const Forest& forest, std::uint32_t tree, std::uint32_t node) {
  NodeData d;
  return readChecked(forest, tree, node, d);
}

FetchResult fetchNode(const Forest& forest, std::uint32_t tree, std::uint32_t node) {
  FetchResult r;
  r.key = nodeKey(forest.id(), tree, node);
  auto d = std::make_shared<NodeData>();
  bool readFailed = false;
  r.error = readChecked(forest, tree, node, *d, &readFailed);
  if (!r.error.empty()) {
    // A server may answer again (a dropped connection, a restart); a local file that
    // cannot be read stays so, like bytes that are wrong, or a server's 404.
    r.retry = readFailed;
    return r;
  }
  const NodeRecord& rec = forest.trees()[tree].nodes[node];
  if (rec.flags & kNodeLeaf) findLeafClusters(*d);
  else d->voxelClusters = std::make_shared<const std::vector<VoxelCluster>>(voxelClusters(d->payload.data(), d->inner));
  r.data = std::move(d);
  return r;
}

FetchQueue::FetchQueue(int workers) {
  try {
    addWorkers(std::max(1, workers));
  } catch (...) {
    stop();  // the workers that started (no destructor runs for a failed constructor)
    throw;
  }
}

void FetchQueue::addWorkers(int n) {
  for (int k = 0; k < n; ++k) {
    std::size_t slot;
    {
      std::lock_guard<std::mutex> lock(mMutex);  // workers reach mActive under it
      slot = mActive.size();
      mActive.emplace_back();
    }
    mWorkers.emplace_back([this, slot] { work(slot); });
  }
}

FetchQueue::~FetchQueue() { stop(); }

void FetchQueue::stop() {
  {
    std::lock_guard<std::mutex> lock(mMutex);
    mStop = true;
    mQueue.clear();
  }
  mWake.notify_all();
  // A server's reads end now, not at their timeouts. Again until no worker reads: one
  // that took its job just before the stop may only start its read after a cancel.
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(mMutex);
      bool reading = false;
      for (const auto& forest : mActive)
        if (forest) {
          forest->source().cancel();
          reading = true;
        }
      if (!reading) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (auto& t : mWorkers) t.join();
}

void FetchQueue::request(const std::shared_ptr<Forest>& forest, std::uint32_t tree, std::uint32_t node, float priority) {
  const std::uint64_t key = nodeKey(forest->id(), tree, node);
  if (mInFlight.count(key)) return;
  auto [it, fresh] = mRequests.try_emplace(key);
  if (fresh) {
    const NodeRecord& r = forest->trees()[tree].nodes[node];
    it->second = Job{forest, key, tree, node, priority, r.payloadBytes, rawPayloadBytes(r)};
  } else {
    it->second.priority = std::max(it->second.priority, priority);
  }
}

FetchIssueStats FetchQueue::issue(std::uint64_t budgetBytes, bool strict, std::uint64_t roomBytes) {
  FetchIssueStats s;
  s.requested = mRequests.size();
  std::vector<Job>& jobs = mIssuing;
  jobs.clear();
  for (auto& [key, job] : mRequests) jobs.push_back(std::move(job));
  mRequests.clear();
  // Highest priority first; the key breaks ties so the order is reproducible.
  std::sort(jobs.begin(), jobs.end(), [](const Job& a, const Job& b) {
    return a.priority != b.priority ? a.priority > b.priority : a.key < b.key;
  });
  std::uint64_t flying = mInFlightBytes.load(), flyingRaw = mInFlightRawBytes.load();
  {
    std::lock_guard<std::mutex> lock(mMutex);
    for (Job& j : jobs) {
      // Always let one request through, however large, so progress never stops.
      // The room is a hard limit: what arrives without room is thrown away.
      if (flyingRaw + j.rawBytes > roomBytes || (flying + j.bytes > budgetBytes && (flying > 0 || strict))) {
        ++s.dropped;
        continue;
      }
      flying += j.bytes;
      flyingRaw += j.rawBytes;
      mInFlightRawBytes += j.rawBytes;
      s.bytesIssued += j.bytes;
      ++s.issued;
      mInFlight.insert(j.key);
      mInFlightBytes += j.bytes;
      mQueue.push_back(std::move(j));
    }
  }
  jobs.clear();  // the dropped ones hold their forests: let them go now
  if (s.issued) mWake.notify_all();
  return s;
}

std::vector<FetchResult> FetchQueue::drain() {
  std::vector<FetchResult> out;
  {
    std::lock_guard<std::mutex> lock(mMutex);
    out.swap(mDone);
  }
  for (const auto& r : out) mInFlight.erase(r.key);
  return out;
}

double FetchQueue::bandwidth() const {
  std::lock_guard<std::mutex> lock(mMutex);
  return mBusySeconds > 0.0 ? double(mBusyBytes) / mBusySeconds : 0.0;
}

std::uint64_t FetchQueue::budgetFor(double seconds, std::uint64_t unmeasured) const {
  const double bw = bandwidth();
  if (bw <= 0.0) return unmeasured;
  return static_cast<std::uint64_t>(std::max(0.0, bw * workers() * seconds));
}

void FetchQueue::work(std::size_t slot) {
  pthread_setname_np(pthread_self(), "fv-io");  // so profilers and top tell the workers apart
  for (;;) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(mMutex);
      mWake.wait(lock, [this] { return mStop || !mQueue.empty(); });
      if (mStop) return;
      job = std::move(mQueue.front());
      mQueue.pop_front();
      mActive[slot] = job.forest;
    }
    const double t0 = wallSeconds();
    FetchResult r;
    try {
      r = fetchNode(*job.forest, job.tree, job.node);
    } catch (const std::exception& e) {
      // Out of memory for a huge payload, say: an exception left in a worker would end
      // the process; the node is reported bad instead, as a corrupt one is.
      r = FetchResult{};
      r.key = job.key;
      r.error = std::string("cannot load: ") + e.what();
    }
    const double dt = wallSeconds() - t0;
    {
      std::lock_guard<std::mutex> lock(mMutex);
      // A decaying sum: the estimate follows the current medium (page cache, disk).
      mBusySeconds = mBusySeconds * 0.98 + dt;
      mBusyBytes = static_cast<std::uint64_t>(double(mBusyBytes) * 0.98) + job.bytes;
      mActive[slot].reset();
      mDone.push_back(std::move(r));
      mInFlightBytes -= job.bytes;
      mInFlightRawBytes -= job.rawBytes;
    }
  }
}

}  // namespace fv
