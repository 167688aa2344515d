#pragma once
// A small HTTP/1.1 file server on 127.0.0.1 for the tests of forests served over
// HTTP: GET of the files under a directory, with byte ranges (206) and keep-alive,
// one thread per connection. Switches make it misbehave the ways real servers do,
// and a latency and a shared link rate make it a network for bench_render.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace fv::test {

class HttpTestServer {
 public:
  explicit HttpTestServer(std::filesystem::path root);
  ~HttpTestServer();
  HttpTestServer(const HttpTestServer&) = delete;
  HttpTestServer& operator=(const HttpTestServer&) = delete;

  // "http://127.0.0.1:PORT"
  std::string url() const;
  int port() const { return mPort; }

  std::atomic<bool> honourRanges{true};  // false: a range request gets the whole file (200)
  std::atomic<bool> failing{false};      // true: every request gets 503
  std::atomic<int> latencyMs{0};         // each response waits this long before it is sent
  std::atomic<double> bytesPerSecond{0};  // > 0: the responses share a link of this rate
  std::atomic<int> failNext{0};          // the next this many requests get 503
  std::atomic<int> rangeSkew{0};         // a 206's Content-Range names bytes this far off (its body is right)
  std::atomic<bool> gzipEncoded{false};  // responses say Content-Encoding: gzip (their bodies are not)
  std::atomic<int> shortLengthNext{0};   // the next this many 206s say a Content-Length 10 short, and send all
  std::atomic<bool> rangeUnknownTotal{false};  // a 206's Content-Range is "Bytes A-B/*"
  std::atomic<std::uint64_t> requests{0}, bodyBytes{0}, connections{0};

 private:
  void acceptLoop();
  void serve(int fd);
  void waitForLink(std::uint64_t bytes);

  std::filesystem::path mRoot;
  int mListen = -1, mPort = 0;
  std::atomic<bool> mStopping{false};
  std::condition_variable mStopped;  // wakes latency waits when the server stops
  std::thread mAccept;
  std::mutex mMutex;
  std::vector<std::thread> mConnections;
  std::vector<int> mOpen;
  std::mutex mLinkMutex;
  double mLinkFreeAt = 0.0;  // steady-clock seconds when the link has sent what is queued
};

}  // namespace fv::test
