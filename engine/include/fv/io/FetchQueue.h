#pragma once
// Asynchronous node fetching (paper §5, "Asynchronous I/O"). During a frame the
// refiner asks for missing nodes with a priority (the parent's projected voxel
// size); at the end of the frame issue() hands the highest-priority requests to the
// I/O workers, as many as the estimated bandwidth allows in one frame, and forgets
// the rest — they are asked for again if still needed. Workers read, check (size,
// CRC, layout, index range) and publish NodeData; the render thread collects them
// with drain(). Nothing here ever makes the render thread wait for I/O.

#include <fv/format/LeafClusters.h>
#include <fv/format/PayloadCodec.h>
#include <fv/format/VoxelClusters.h>
#include <fv/io/Forest.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace fv {

// A checked payload in RAM, ready to become a GPU buffer as it is.
struct NodeData {
  std::uint64_t key = 0;
  std::uint32_t tree = 0, node = 0;
  std::vector<std::uint8_t> payload;  // raw (decompressed)
  std::uint64_t readBytes = 0;        // as read: compressed, where it was stored so
  LeafView leaf;    // offsets, for leaves
  InnerView inner;  // offsets, for inner nodes
  // For the renderer's cluster culling, found here off the render thread.
  LeafClusterList clusters[1 + kMaxLeafLods];  // leaves: per level (0 the leaf itself, LeafView::level)
  VoxelClusterList voxelClusters;              // inner nodes
  std::uint64_t bytes() const {
    std::uint64_t k = voxelClusters ? voxelClusters->size() * sizeof(VoxelCluster) : 0;
    for (const LeafClusterList& c : clusters) k += c ? c->size() * sizeof(LeafCluster) : 0;
    return payload.size() + k + sizeof(NodeData);
  }
};

struct FetchResult {
  std::uint64_t key = 0;
  std::shared_ptr<NodeData> data;  // null when the read or the checks failed
  std::string error;
  bool retry = false;  // failed, but worth asking for again later (a server's read failed)
};

struct FetchIssueStats {
  std::uint64_t requested = 0, issued = 0, dropped = 0, bytesIssued = 0;
};

class FetchQueue {
 public:
  explicit FetchQueue(int workers = 2);
  ~FetchQueue();
  FetchQueue(const FetchQueue&) = delete;
  FetchQueue& operator=(const FetchQueue&) = delete;

  // Render thread: asks for a node for this frame; repeated asks keep the highest
  // priority. Nodes already in flight are ignored.
  void request(const std::shared_ptr<Forest>& forest, std::uint32_t tree, std::uint32_t node, float priority);
  // Render thread, end of frame: issues requests in priority order until about
  // budgetBytes of payload are in flight, as stored (what is read), and no more than
  // roomBytes of it as it will be held (decompressed: PayloadCompression.h), and
  // forgets the others. With nothing in flight the first goes whatever its stored
  // size (progress never stops), unless `strict`; never past roomBytes.
  FetchIssueStats issue(std::uint64_t budgetBytes, bool strict = false, std::uint64_t roomBytes = ~0ull);
  // Render thread: everything completed since the last call.
  std::vector<FetchResult> drain();

  // Render thread: issued and not yet drained. A read finished since the last drain()
  // still counts: its result waits for the next frame, and a frame that saw none
  // pending would take the stream for done (HeadlessRun's wait for the first view,
  // FrameDriver's rebuild of a frozen cut).
  std::uint64_t inFlight() const { return mInFlight.size(); }
  std::uint64_t inFlightBytes() const { return mInFlightBytes.load(); }
  // Measured throughput of one worker (bytes per second of reading, decoding and
  // checking), 0 until measured.
  double bandwidth() const;
  int workers() const { return static_cast<int>(mWorkers.size()); }
  // Starts `n` more workers (the thread that owns the queue only).
  void addWorkers(int n);
  // The payload bytes all workers get through in `seconds` at the measured rate
  // (`unmeasured` before anything was measured), for issue()'s budget.
  std::uint64_t budgetFor(double seconds, std::uint64_t unmeasured = 16ull << 20) const;

 private:
  struct Job {
    std::shared_ptr<Forest> forest;
    std::uint64_t key;
    std::uint32_t tree, node;
    float priority;
    std::uint64_t bytes;     // as stored: what is read
    std::uint64_t rawBytes;  // as held once decompressed
  };
  void work(std::size_t slot);
  // Stops and joins the workers, cancelling reads in flight.
  void stop();

  std::unordered_map<std::uint64_t, Job> mRequests;  // this frame's asks (render thread only)
  std::vector<Job> mIssuing;                         // issue()'s sorted copy, kept for its memory
  std::unordered_set<std::uint64_t> mInFlight;       // render thread only
  mutable std::mutex mMutex;
  std::condition_variable mWake;
  std::deque<Job> mQueue;
  std::vector<FetchResult> mDone;
  bool mStop = false;
  std::atomic<std::uint64_t> mInFlightBytes{0};  // of the jobs queued or being read
  std::atomic<std::uint64_t> mInFlightRawBytes{0};  // the same, as they will be held
  double mBusySeconds = 0.0;
  std::uint64_t mBusyBytes = 0;
  std::vector<std::thread> mWorkers;
  // The forest each worker is reading from (slot by worker), for the destructor to
  // cancel those reads.
  std::vector<std::shared_ptr<Forest>> mActive;
};

// Reads and checks one payload now (the workers' job, also for tools and tests).
FetchResult fetchNode(const Forest& forest, std::uint32_t tree, std::uint32_t node);
// The same read and checks without what the renderer derives from the payload (its
// clusters): "" or what is wrong.
std::string checkNode(const Forest& forest, std::uint32_t tree, std::uint32_t node);

}  // namespace fv
