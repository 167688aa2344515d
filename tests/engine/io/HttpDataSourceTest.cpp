// Forests served over HTTP (HttpDataSource) against the same forest on disk, and
// the ways a server fails, each a one-line error naming the URL, never a hang.
#include "../../support/HttpTestServer.h"
#include "SmallForest.h"

#include <fv/build/ForestBuilder.h>
#include <fv/cache/NodeStore.h>
#include <fv/core/Error.h>
#include <fv/format/PayloadCompression.h>
#include <fv/io/FetchQueue.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <thread>

namespace {

namespace fs = std::filesystem;

const fv::test::ScratchDir& forestDir() { return fv::test::smallForestDir(); }

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const fv::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(HttpDataSource, ReadsWhatTheLocalFilesHold) {
  fv::test::HttpTestServer server(forestDir().path());
  const std::string url = server.url() + "/s.fvf";
  ASSERT_TRUE(fv::isRemoteLocation(url));
  ASSERT_TRUE(fv::isRemoteLocation("HTTPS://example.org/x.fvf"));
  ASSERT_FALSE(fv::isRemoteLocation((forestDir() / "s.fvf").string()));
  ASSERT_FALSE(fv::isRemoteLocation("http:/x.fvf"));
  auto local = fv::openLocalDataSource((forestDir() / "s.fvf").string());
  auto http = fv::openDataSource(url + "/");  // a trailing slash names the same directory
  EXPECT_EQ(http->location(), url);
  EXPECT_TRUE(http->remote());
  EXPECT_FALSE(local->remote());

  std::vector<std::uint8_t> a, b;
  std::string error;
  ASSERT_TRUE(local->readAll("forest.json", a, &error)) << error;
  ASSERT_TRUE(http->readAll("forest.json", b, &error)) << error;
  EXPECT_EQ(a, b);
  const std::uint64_t dat = fs::file_size(forestDir() / "s.fvf" / "tree-0.dat");
  for (const auto& [offset, size] : std::vector<std::pair<std::uint64_t, std::size_t>>{{0, 48}, {1, 1}, {dat - 7, 7}, {dat / 2, 4096}}) {
    ASSERT_TRUE(local->read("tree-0.dat", offset, size, a, &error)) << error;
    ASSERT_TRUE(http->read("tree-0.dat", offset, size, b, &error)) << error;
    EXPECT_EQ(a, b) << "bytes " << offset << " + " << size;
  }
  EXPECT_TRUE(http->read("tree-0.dat", 5, 0, b, &error));
  EXPECT_TRUE(b.empty());

  // The whole forest over HTTP: every node fetched, decoded and checked, byte for
  // byte what the local forest holds.
  auto remote = fv::Forest::open(fv::openDataSource(url));
  auto onDisk = fv::Forest::openLocal((forestDir() / "s.fvf").string());
  const auto& nodes = onDisk->trees()[0].nodes;
  ASSERT_EQ(remote->trees()[0].nodes.size(), nodes.size());
  fv::FetchQueue q(2);
  for (std::uint32_t n = 0; n < nodes.size(); ++n) q.request(remote, 0, n, float(n));
  EXPECT_EQ(q.issue(1ull << 30).issued, nodes.size());
  std::size_t done = 0;
  for (int i = 0; i < 5000 && done < nodes.size(); ++i) {
    for (const fv::FetchResult& r : q.drain()) {
      ASSERT_TRUE(r.data) << r.error;
      ASSERT_TRUE(local->read("tree-0.dat", nodes[r.data->node].payloadOffset, nodes[r.data->node].payloadBytes, a, &error));
      ASSERT_EQ(fv::unpackPayload(nodes[r.data->node], a), "");  // the fetched one is held raw
      EXPECT_EQ(r.data->payload, a) << "node " << r.data->node;
      ++done;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_EQ(done, nodes.size());
  // Every read went to the server, on connections kept and reused: one per handle
  // (the opening thread's, the two workers').
  EXPECT_GE(server.requests.load(), nodes.size());
  EXPECT_LE(server.connections.load(), 4u);
}

TEST(HttpDataSource, FailuresNameTheUrlAndWhatWentWrong) {
  fv::test::HttpTestServer server(forestDir().path());
  const std::string url = server.url() + "/s.fvf";
  std::string e = errorOf([&] { fv::Forest::open(fv::openDataSource(server.url() + "/nope.fvf")); });
  EXPECT_NE(e.find(server.url() + "/nope.fvf/forest.json"), std::string::npos) << e;
  EXPECT_NE(e.find("HTTP 404"), std::string::npos) << e;

  auto http = fv::openDataSource(url);
  std::vector<std::uint8_t> b;
  std::string error;
  const std::uint64_t dat = fs::file_size(forestDir() / "s.fvf" / "tree-0.dat");
  EXPECT_FALSE(http->read("tree-0.dat", dat + 10, 4, b, &error));
  EXPECT_NE(error.find("end of file"), std::string::npos) << error;
  EXPECT_FALSE(http->read("tree-0.dat", dat - 2, 4, b, &error));  // 2 of the 4 bytes are there
  EXPECT_NE(error.find("end of file"), std::string::npos) << error;
  EXPECT_FALSE(http->readAll("tree-0.dat", b, &error, 1000));
  EXPECT_NE(error.find("more than 1000 bytes"), std::string::npos) << error;
  // Names from a damaged manifest never leave the forest's directory.
  for (const char* name : {"../s.ply", "a/b", ".hidden", "x?y=1", ""}) {
    EXPECT_FALSE(http->read(name, 0, 4, b, &error)) << name;
    EXPECT_NE(error.find("not a file name"), std::string::npos) << error;
  }

  // A failure or two is tried again at once, and the read succeeds.
  server.failNext = 2;
  EXPECT_TRUE(http->read("tree-0.dat", 0, 48, b, &error)) << error;
  EXPECT_EQ(server.failNext.load(), 0);
  // A server that ignores byte ranges serves a read from a file's start, no other.
  server.honourRanges = false;
  std::vector<std::uint8_t> head;
  ASSERT_TRUE(http->read("tree-0.dat", 0, 48, head, &error)) << error;
  EXPECT_EQ(head.size(), 48u);
  EXPECT_FALSE(http->read("tree-0.dat", 100, 48, b, &error));
  EXPECT_NE(error.find("byte-range requests"), std::string::npos) << error;
  server.honourRanges = true;
  // A 206 must say it holds the bytes asked for, and an encoded body is no file's bytes.
  server.rangeSkew = 8;
  EXPECT_FALSE(http->read("tree-0.dat", 100, 48, b, &error));
  EXPECT_NE(error.find("the server answered for bytes 'bytes 108-155/"), std::string::npos) << error;
  server.rangeSkew = 0;
  server.gzipEncoded = true;
  EXPECT_FALSE(http->read("tree-0.dat", 100, 48, b, &error));
  EXPECT_NE(error.find("Content-Encoding: gzip"), std::string::npos) << error;
  server.gzipEncoded = false;
  // A Content-Length 10 short leaves 10 bytes on the connection: that answer is an
  // error, and the connection is not used again (the next node on it failed for
  // good, "Received HTTP/0.9").
  std::vector<std::uint8_t> whole, next;
  ASSERT_TRUE(http->read("tree-0.dat", 100, 48, whole, &error)) << error;
  server.shortLengthNext = 1;
  EXPECT_FALSE(http->read("tree-0.dat", 100, 48, b, &error));
  EXPECT_NE(error.find("the server sent 38 of the 48 bytes asked for (100-147)"), std::string::npos) << error;
  EXPECT_TRUE(http->read("tree-0.dat", 100, 48, next, &error)) << error;
  EXPECT_EQ(next, whole);
  // Content-Range's unit is case-blind and its total may be unknown (RFC 9110).
  server.rangeUnknownTotal = true;
  EXPECT_TRUE(http->read("tree-0.dat", 100, 48, next, &error)) << error;
  EXPECT_EQ(next, whole);
  server.rangeUnknownTotal = false;

  // Nothing listening: the address named, at once (a refusal is not retried).
  std::string gone;
  {
    fv::test::HttpTestServer other(forestDir().path());
    gone = other.url();
  }
  const auto t0 = std::chrono::steady_clock::now();
  e = errorOf([&] { fv::Forest::open(fv::openDataSource(gone + "/s.fvf")); });
  EXPECT_NE(e.find(gone + "/s.fvf/forest.json"), std::string::npos) << e;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));

  e = errorOf([&] { fv::openDataSource(url + "?token=1"); });
  EXPECT_NE(e.find("query or fragment"), std::string::npos) << e;
  // A password in the URL is not repeated in messages.
  auto withPassword = fv::openDataSource("http://user:secret@127.0.0.1:1/x.fvf");
  EXPECT_EQ(withPassword->location(), "http://***@127.0.0.1:1/x.fvf");
  EXPECT_EQ(fv::openDataSource("https://TOKEN@example.org/x.fvf")->location(), "https://***@example.org/x.fvf");
}

// A server that stops answering: the nodes it fails are logged once, their parents
// drawn meanwhile, and asked for again later instead of skipped for good (a local
// file's bad bytes are: NodeStore.ACorruptPayloadIsLoggedOnceAndNeverAskedForAgain).
TEST(HttpDataSource, NodesAServerFailsAreAskedForAgainLater) {
  fv::test::ScratchDir d;
  fs::copy(forestDir() / "s.fvf", d / "s.fvf");
  fv::test::HttpTestServer server(d.path());
  auto forest = fv::Forest::open(fv::openDataSource(server.url() + "/s.fvf"));
  std::vector<std::string> log;
  fv::NodeStore store({}, [&](const std::string& m) { log.push_back(m); });
  server.failing = true;
  store.request(forest, 0, 1, 1.0f);
  store.issue(1ull << 30);
  for (int i = 0; i < 2000 && store.retryCount() == 0; ++i) {
    store.collect();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_EQ(store.retryCount(), 1u);
  EXPECT_FALSE(store.bad(*forest, 0, 1));
  ASSERT_EQ(log.size(), 1u);
  EXPECT_NE(log[0].find("tree 0 node 1"), std::string::npos) << log[0];
  EXPECT_NE(log[0].find("HTTP 503"), std::string::npos) << log[0];
  EXPECT_NE(log[0].find(server.url()), std::string::npos) << log[0];
  // Not asked for again at once (a second later the wait is over).
  store.request(forest, 0, 1, 1.0f);
  EXPECT_EQ(store.issue(1ull << 30).issued, 0u);
  server.failing = false;
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  store.request(forest, 0, 1, 1.0f);
  EXPECT_EQ(store.issue(1ull << 30).issued, 1u);
  for (int i = 0; i < 2000 && !store.contains(*forest, 0, 1); ++i) {
    store.collect();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_TRUE(store.contains(*forest, 0, 1));
  EXPECT_EQ(store.retryCount(), 0u);
  EXPECT_EQ(log.size(), 1u);
  // A file the server does not have (404) is not a failure to wait out: skipped.
  fs::rename(d / "s.fvf" / "tree-0.dat", d / "gone.dat");
  store.request(forest, 0, 2, 1.0f);
  store.issue(1ull << 30);
  for (int i = 0; i < 2000 && !store.bad(*forest, 0, 2); ++i) {
    store.collect();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_TRUE(store.bad(*forest, 0, 2));
  EXPECT_EQ(store.retryCount(), 0u);
  // Every node skipped for that one reason: the first five are named, then one line
  // says more are (a server refusing every range wrote one line per node).
  const std::uint32_t nodes = static_cast<std::uint32_t>(forest->trees()[0].nodes.size());
  ASSERT_GE(nodes, 9u);
  for (std::uint32_t n = 3; n < nodes; ++n) store.request(forest, 0, n, 1.0f);
  store.issue(1ull << 30);
  for (int i = 0; i < 4000 && !store.bad(*forest, 0, nodes - 1); ++i) {
    store.collect();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  store.collect();
  std::size_t named = 0, more = 0;
  for (const std::string& m : log) {
    named += m.rfind("skipping a node: ", 0) == 0;
    more += m.rfind("skipping more nodes of this forest for the same reason", 0) == 0;
  }
  EXPECT_EQ(named, 5u);
  EXPECT_EQ(more, 1u);
}

// A server that takes a request and answers nothing would hold a worker for the
// transfer's timeouts, and with it the program's exit (Ctrl-C, a closed window):
// the fetch queue cancels its workers' reads when it goes. Later reads still work.
TEST(HttpDataSource, ASilentServerDoesNotHoldUpTheEnd) {
  fv::test::HttpTestServer server(forestDir().path());
  auto forest = fv::Forest::open(fv::openDataSource(server.url() + "/s.fvf"));
  server.latencyMs = 60000;
  const std::uint64_t opened = server.requests.load();
  const auto t0 = std::chrono::steady_clock::now();
  {
    fv::FetchQueue q(2);
    q.request(forest, 0, 1, 1.0f);
    EXPECT_EQ(q.issue(1ull << 30).issued, 1u);
    while (server.requests.load() == opened && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10))
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    EXPECT_EQ(server.requests.load(), opened + 1);  // the node's read waits on the server
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
  server.latencyMs = 0;
  std::vector<std::uint8_t> b;
  std::string error;
  EXPECT_TRUE(forest->source().read("tree-0.dat", 0, 48, b, &error)) << error;
}

// cancel() is the data source's: a fetch queue that goes ends the reads of another
// queue on the same forest too. Those nodes were not found bad, so the store asks for
// them again rather than skipping them for good.
TEST(HttpDataSource, AReadAnotherQueueCancelledIsAskedForAgain) {
  fv::test::HttpTestServer server(forestDir().path());
  auto forest = fv::Forest::open(fv::openDataSource(server.url() + "/s.fvf"));
  server.latencyMs = 60000;
  const std::uint64_t opened = server.requests.load();
  const auto waitRequests = [&](std::uint64_t n) {
    return fv::test::waitUntil([&] { return server.requests.load() >= n; }, 10.0);
  };
  fv::FetchQueue kept(1);
  kept.request(forest, 0, 1, 1.0f);
  ASSERT_EQ(kept.issue(1ull << 30).issued, 1u);
  ASSERT_TRUE(waitRequests(opened + 1));
  {
    fv::FetchQueue gone(1);
    gone.request(forest, 0, 2, 1.0f);
    ASSERT_EQ(gone.issue(1ull << 30).issued, 1u);
    ASSERT_TRUE(waitRequests(opened + 2));
  }
  std::vector<fv::FetchResult> done;
  fv::test::waitUntil([&] { return !(done = kept.drain()).empty(); }, 10.0);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_FALSE(done[0].data);
  EXPECT_TRUE(done[0].retry) << done[0].error;
  server.latencyMs = 0;
}

// fv-info takes a forest's URL as it takes its directory: the same description, and
// --verify reads every payload from the server, so bytes the server changed are
// found with their tree and node. Credentials in the URL are never printed.
TEST(HttpDataSource, FvInfoDescribesAndVerifiesAForestOnAServer) {
  fv::test::ScratchDir d;
  fs::copy(forestDir() / "s.fvf", d / "s.fvf");
  fv::test::HttpTestServer server(d.path());
  const std::string url = server.url() + "/s.fvf";
  const auto local = fv::test::runTool("fv-info", {(d / "s.fvf").string(), "--json"});
  ASSERT_EQ(local.status, 0) << local.err;
  const auto http = fv::test::runTool("fv-info", {url, "--json", "--verify"});
  ASSERT_EQ(http.status, 0) << http.err;
  nlohmann::json a = nlohmann::json::parse(local.out), b = nlohmann::json::parse(http.out);
  EXPECT_EQ(b["forest"], url);
  EXPECT_EQ(b["verify"], "ok");
  a.erase("forest"), b.erase("forest"), b.erase("verify");
  EXPECT_EQ(a, b);

  // One byte of a payload changed on the server (its index and forest.json as they were).
  const auto idx = fv::Forest::openLocal((d / "s.fvf").string());
  const fv::NodeRecord& r = idx->trees()[0].nodes.back();
  {
    std::fstream f(d / "s.fvf" / "tree-0.dat", std::ios::in | std::ios::out | std::ios::binary);
    ASSERT_TRUE(f);
    f.seekg(static_cast<std::streamoff>(r.payloadOffset + r.payloadBytes / 2));
    const char c = static_cast<char>(f.get() ^ 0x10);
    f.seekp(static_cast<std::streamoff>(r.payloadOffset + r.payloadBytes / 2));
    f.put(c);
  }
  const std::string secret = server.url().replace(0, 7, "http://someone:s3cret@") + "/s.fvf";
  const auto plain = fv::test::runTool("fv-info", {secret});
  EXPECT_EQ(plain.status, 0) << plain.err;  // only --verify reads payloads
  EXPECT_EQ(plain.out.find("s3cret"), std::string::npos) << plain.out;
  EXPECT_NE(plain.out.find("***@"), std::string::npos) << plain.out;
  const std::uint64_t before = server.requests.load();
  const auto bad = fv::test::runTool("fv-info", {secret, "--verify"});
  EXPECT_EQ(bad.status, 1);
  const std::string node = "tree 0 node " + std::to_string(idx->trees()[0].nodes.size() - 1);
  EXPECT_NE(bad.err.find("verify failed: "), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find(node), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("/s.fvf/tree-0.dat"), std::string::npos) << bad.err;
  EXPECT_EQ(bad.err.find("s3cret"), std::string::npos) << bad.err;
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  // It read the payloads from the server: more than the manifest, the index and
  // the data file's two probes an open makes.
  EXPECT_GT(server.requests.load(), before + 4);
  // A server without the forest: one line naming the URL.
  const auto none = fv::test::runTool("fv-info", {server.url() + "/none.fvf"});
  EXPECT_EQ(none.status, 1);
  EXPECT_NE(none.err.find(server.url() + "/none.fvf/forest.json"), std::string::npos) << none.err;
}
