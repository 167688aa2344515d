#include "HttpTestServer.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <cctype>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace fv::test {
namespace {

bool sendAll(int fd, const char* data, std::size_t size) {
  while (size) {
    const ssize_t n = ::send(fd, data, size, MSG_NOSIGNAL);
    if (n <= 0) return false;
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

}  // namespace

HttpTestServer::HttpTestServer(std::filesystem::path root) : mRoot(std::move(root)) {
  mListen = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (mListen < 0) throw std::runtime_error("HttpTestServer: no socket");
  const int on = 1;
  ::setsockopt(mListen, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;  // any free port
  socklen_t len = sizeof a;
  if (::bind(mListen, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(mListen, 16) != 0 ||
      ::getsockname(mListen, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    ::close(mListen);
    throw std::runtime_error("HttpTestServer: cannot listen on 127.0.0.1");
  }
  mPort = ntohs(a.sin_port);
  mAccept = std::thread([this] { acceptLoop(); });
}

HttpTestServer::~HttpTestServer() {
  {
    std::lock_guard<std::mutex> lock(mMutex);
    mStopping = true;
  }
  mStopped.notify_all();
  ::shutdown(mListen, SHUT_RDWR);
  mAccept.join();
  ::close(mListen);
  {
    std::lock_guard<std::mutex> lock(mMutex);
    for (int fd : mOpen) ::shutdown(fd, SHUT_RDWR);  // ends their reads
  }
  for (std::thread& t : mConnections) t.join();
}

void HttpTestServer::waitForLink(std::uint64_t bytes) {
  const double rate = bytesPerSecond.load();
  if (rate <= 0.0) return;
  const auto now = [] { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); };
  double done;
  {
    // The responses queue for the one link: each takes its bytes' time after the
    // ones before it.
    std::lock_guard<std::mutex> lock(mLinkMutex);
    mLinkFreeAt = std::max(mLinkFreeAt, now()) + double(bytes) / rate;
    done = mLinkFreeAt;
  }
  const double wait = done - now();
  if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
}

std::string HttpTestServer::url() const { return "http://127.0.0.1:" + std::to_string(mPort); }

void HttpTestServer::acceptLoop() {
  while (!mStopping) {
    const int fd = ::accept4(mListen, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) {
      if (mStopping) return;
      continue;
    }
    const int on = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
    ++connections;
    std::lock_guard<std::mutex> lock(mMutex);
    mOpen.push_back(fd);
    mConnections.emplace_back([this, fd] { serve(fd); });
  }
}

void HttpTestServer::serve(int fd) {
  std::string in;
  char buf[4096];
  bool keepAlive = true;
  while (keepAlive && !mStopping) {
    // One request's head.
    std::size_t end;
    while ((end = in.find("\r\n\r\n")) == std::string::npos && in.size() < 65536) {
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n <= 0) {
        keepAlive = false;
        break;
      }
      in.append(buf, static_cast<std::size_t>(n));
    }
    if (!keepAlive || end == std::string::npos) break;
    const std::string head = in.substr(0, end);
    in.erase(0, end + 4);
    ++requests;
    std::istringstream lines(head);
    std::string method, target, version, line, range;
    lines >> method >> target >> version;
    std::getline(lines, line);
    while (std::getline(lines, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const std::size_t colon = line.find(':');
      if (colon == std::string::npos) continue;
      const std::string name = lower(line.substr(0, colon));
      std::string value = line.substr(colon + 1);
      value.erase(0, value.find_first_not_of(' '));
      if (name == "range") range = value;
      if (name == "connection" && lower(value) == "close") keepAlive = false;
    }
    const auto reply = [&](const std::string& status, const std::string& headers, const std::string& body,
                           std::size_t shortBy = 0) {
      if (latencyMs > 0) {
        std::unique_lock<std::mutex> lock(mMutex);
        mStopped.wait_for(lock, std::chrono::milliseconds(latencyMs.load()), [this] { return mStopping.load(); });
      }
      waitForLink(body.size());
      // Head and body in one send: two would wait out the client's delayed ACK.
      const std::string r = "HTTP/1.1 " + status + "\r\nContent-Length: " + std::to_string(body.size() - shortBy) + "\r\n" +
                            (gzipEncoded ? "Content-Encoding: gzip\r\n" : "") + headers + "\r\n" + body;
      bodyBytes += body.size();
      if (!shortBy) return sendAll(fd, r.data(), r.size());
      // The bytes past the Content-Length come in a later read, as the next answer's
      // start (in one read with the rest, libcurl sees them as excess and closes).
      if (!sendAll(fd, r.data(), r.size() - shortBy)) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      return sendAll(fd, r.data() + r.size() - shortBy, shortBy);
    };
    bool sent = false;
    std::filesystem::path file = mRoot / target.substr(target.empty() ? 0 : 1);
    std::error_code ec;
    int fail = failNext.load();
    while (fail > 0 && !failNext.compare_exchange_weak(fail, fail - 1)) {}
    if (failing || fail > 0) {
      sent = reply("503 Service Unavailable", "", "");
    } else if (method != "GET" || target.find("..") != std::string::npos || !std::filesystem::is_regular_file(file, ec)) {
      sent = reply("404 Not Found", "", "");
    } else {
      const std::uint64_t size = std::filesystem::file_size(file, ec);
      const auto bytes = [&](std::uint64_t from, std::uint64_t count) {
        std::string b(count, '\0');
        std::ifstream f(file, std::ios::binary);
        f.seekg(static_cast<std::streamoff>(from));
        f.read(b.data(), static_cast<std::streamsize>(count));
        return b;
      };
      unsigned long long a = 0, b = 0;
      char dash = 0;
      std::istringstream r(range.size() > 6 && range.compare(0, 6, "bytes=") == 0 ? range.substr(6) : "");
      const bool ranged = honourRanges && (r >> a >> dash) && dash == '-';
      if (!ranged) {
        sent = reply("200 OK", "", bytes(0, size));
      } else if (a >= size) {
        sent = reply("416 Range Not Satisfiable", "Content-Range: bytes */" + std::to_string(size) + "\r\n", "");
      } else {
        if (!(r >> b) || b >= size) b = size - 1;
        const unsigned long long skew = static_cast<unsigned long long>(rangeSkew.load());
        int shortNow = shortLengthNext.load();
        while (shortNow > 0 && !shortLengthNext.compare_exchange_weak(shortNow, shortNow - 1)) {}
        const bool cut = shortNow > 0 && b - a + 1 > 10;
        sent = reply("206 Partial Content",
                     std::string("Content-Range: ") + (rangeUnknownTotal ? "Bytes " : "bytes ") + std::to_string(a + skew) + "-" +
                         std::to_string(b + skew) + "/" + (rangeUnknownTotal ? "*" : std::to_string(size)) + "\r\n",
                     bytes(a, b - a + 1), cut ? 10 : 0);
      }
    }
    if (!sent) break;
  }
  std::lock_guard<std::mutex> lock(mMutex);
  mOpen.erase(std::find(mOpen.begin(), mOpen.end(), fd));
  ::close(fd);
}

}  // namespace fv::test
