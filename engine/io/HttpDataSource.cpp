// DataSource over HTTP(S) with libcurl: a forest is static files, so any web server
// that answers byte-range requests (RFC 9110 Range, status 206) serves one. Each read
// is one ranged GET; handles are pooled, so an I/O worker reuses its connection
// (keep-alive) instead of a TCP and TLS handshake per node.

#include <fv/io/DataSource.h>

#include <fv/core/Error.h>
#include <fv/core/Text.h>

#include <curl/curl.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <thread>

namespace fv {
namespace {

// The URL for messages: credentials in it ("http://user:secret@host/", a token as
// the user name) are not repeated.
std::string redacted(const std::string& url) {
  const std::size_t scheme = url.find("://");
  if (scheme == std::string::npos) return url;
  const std::size_t hostEnd = url.find('/', scheme + 3);
  const std::size_t at = url.rfind('@', hostEnd == std::string::npos ? std::string::npos : hostEnd);
  if (at == std::string::npos || at < scheme + 3) return url;
  return url.substr(0, scheme + 3) + "***" + url.substr(at);
}

// The names a forest's files have (forest.json, tree-K.idx, tree-K.dat): a name
// from a damaged or hostile manifest cannot reach outside the forest's directory
// or change the request.
bool plainName(const std::string& name) {
  if (name.empty() || name[0] == '.') return false;
  return std::all_of(name.begin(), name.end(), [](unsigned char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '-';
  });
}

// Where a response's body goes: at most `limit` bytes, the rest refused (which ends
// the transfer), noting that there was more.
struct Sink {
  std::vector<std::uint8_t>* out;
  std::uint64_t limit;
  bool more = false;
};

std::size_t onData(char* data, std::size_t size, std::size_t count, void* user) {
  auto* sink = static_cast<Sink*>(user);
  const std::size_t bytes = size * count;
  const std::uint64_t room = sink->limit - std::min<std::uint64_t>(sink->limit, sink->out->size());
  if (bytes > room) {
    sink->out->insert(sink->out->end(), data, data + room);
    sink->more = true;
    return 0;  // CURLE_WRITE_ERROR: we have what we asked for, or more than a file may be
  }
  sink->out->insert(sink->out->end(), data, data + bytes);
  return bytes;
}

// What the response's headers say that the body alone does not: which bytes it
// holds, and whether it is encoded (gzip: the bytes on the wire are not the file's).
struct Headers {
  std::string contentRange, contentEncoding;
};

std::size_t onHeader(char* data, std::size_t size, std::size_t count, void* user) {
  auto* h = static_cast<Headers*>(user);
  const std::size_t bytes = size * count;
  std::string line(data, bytes);
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
  const std::size_t colon = line.find(':');
  if (line.rfind("HTTP/", 0) == 0) *h = Headers{};  // a redirect's headers before the answer's
  if (colon == std::string::npos) return bytes;
  std::string value = line.substr(colon + 1);
  value.erase(0, value.find_first_not_of(" \t"));
  while (!value.empty() && (value.back() == ' ' || value.back() == '\t')) value.pop_back();
  const std::string key = line.substr(0, colon);
  if (equalsIgnoringCase(key, "Content-Range")) h->contentRange = value;
  if (equalsIgnoringCase(key, "Content-Encoding")) h->contentEncoding = value;
  return bytes;
}

// What a 206's "Content-Range: bytes FIRST-LAST/TOTAL" says of a request for
// [offset, offset + size): "" when it is those bytes, or those up to the file's end
// (a server ends a range at the end of the file: `*end` is that end, else 0); else
// what is wrong with it.
std::string rangeProblem(const std::string& contentRange, std::uint64_t offset, std::size_t size, std::uint64_t* end) {
  unsigned long long first = 0, last = 0, total = 0;
  *end = 0;
  // RFC 9110: the unit is case-blind, and the total may be unknown ("/*").
  const bool unit = contentRange.size() > 6 && startsWithIgnoringCase(contentRange, "bytes ");
  int at = 0;
  const bool parsed = unit && std::sscanf(contentRange.c_str() + 6, "%llu-%llu/%n", &first, &last, &at) == 2 && at > 0;
  const std::string rest = parsed ? contentRange.substr(6 + static_cast<std::size_t>(at)) : "";
  const bool known = parsed && !rest.empty() && std::sscanf(rest.c_str(), "%llu", &total) == 1;
  const std::uint64_t want = offset + size - 1;
  if (parsed && (known || rest == "*") && first == offset && last == want) return "";
  if (known && first == offset && last < want && last + 1 == total) {
    *end = total;
    return "";
  }
  return "the server answered for bytes '" + contentRange + "' when asked for " + std::to_string(offset) + "-" +
         std::to_string(want);
}

class HttpDataSource final : public DataSource {
 public:
  explicit HttpDataSource(std::string url) : mUrl(std::move(url)) {
    while (mUrl.size() > 1 && mUrl.back() == '/') mUrl.pop_back();
    mShown = redacted(mUrl);
    static std::once_flag once;
    std::call_once(once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
  }
  ~HttpDataSource() override {
    for (CURL* h : mIdle) curl_easy_cleanup(h);
  }

  std::string location() const override { return mShown; }
  bool remote() const override { return true; }
  void cancel() override { ++mEpoch; }

  bool read(const std::string& file, std::uint64_t offset, std::size_t size, std::vector<std::uint8_t>& out,
            std::string* error, bool* transient = nullptr) override {
    out.clear();
    if (transient) *transient = false;
    if (size == 0) return true;
    return fetch(file, offset, size, size, out, error, transient);
  }

  bool readAll(const std::string& file, std::vector<std::uint8_t>& out, std::string* error,
               std::uint64_t maxBytes) override {
    out.clear();
    return fetch(file, 0, 0, maxBytes, out, error, nullptr);
  }

 private:
  // A GET of `file`: bytes [offset, offset + size) when size > 0, else the whole
  // file of at most `limit` bytes. Transient failures (a dropped connection, a
  // timeout, a server's 5xx) are tried again twice before the read fails (and the
  // node store asks for the node again later: remote()).
  bool fetch(const std::string& file, std::uint64_t offset, std::size_t size, std::uint64_t limit,
             std::vector<std::uint8_t>& out, std::string* error, bool* later) {
    const std::string name = mShown + "/" + file;
    if (!plainName(file)) {
      if (error) *error = name + ": not a file name a forest has";
      return false;
    }
    const std::uint64_t epoch = mEpoch.load();  // cancel() from here on ends this read
    for (int attempt = 1;; ++attempt) {
      bool transient = false;
      out.clear();
      if (once(file, offset, size, limit, epoch, out, error, &transient)) return true;
      // A cancelled read says nothing of the node: asked for again, it may well come
      // (cancel() is the source's, so another fetch queue's shutdown can end it).
      const bool cancelled = mEpoch.load() != epoch;
      if (!transient || attempt == 3 || cancelled) {
        if (later) *later = transient || cancelled;
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(200 * attempt * attempt));
      if (mEpoch.load() != epoch) {
        if (error) *error = name + ": cancelled";
        if (later) *later = true;
        return false;
      }
    }
  }

  // One request; true on success. `transient`: a failure worth another try.
  bool once(const std::string& file, std::uint64_t offset, std::size_t size, std::uint64_t limit, std::uint64_t epoch,
            std::vector<std::uint8_t>& out, std::string* error, bool* transient) {
    const std::string name = mShown + "/" + file;
    const auto fail = [&](const std::string& why, bool retry) {
      if (error) *error = name + ": " + why;
      *transient = retry;
      return false;
    };
    CURL* h = take();
    if (!h) return fail("cannot start an HTTP transfer (libcurl)", false);
    const std::string url = mUrl + "/" + file;
    Sink sink{&out, limit};
    char curlError[CURL_ERROR_SIZE] = {0};
    curl_easy_setopt(h, CURLOPT_URL, url.c_str());
    if (curl_easy_setopt(h, CURLOPT_PROTOCOLS_STR, "http,https") != CURLE_OK ||
        curl_easy_setopt(h, CURLOPT_REDIR_PROTOCOLS_STR, "http,https") != CURLE_OK) {
      give(h);
      return fail("this libcurl cannot restrict itself to HTTP and HTTPS", false);
    }
    curl_easy_setopt(h, CURLOPT_FOLLOWLOCATION, 1L);
    curl_easy_setopt(h, CURLOPT_MAXREDIRS, 5L);
    curl_easy_setopt(h, CURLOPT_NOSIGNAL, 1L);  // several threads; no SIGALRM for DNS timeouts
    curl_easy_setopt(h, CURLOPT_CONNECTTIMEOUT, 10L);
    // A stalled transfer ends instead of holding an I/O worker: under 1 KB/s for 20 s.
    curl_easy_setopt(h, CURLOPT_LOW_SPEED_LIMIT, 1024L);
    curl_easy_setopt(h, CURLOPT_LOW_SPEED_TIME, 20L);
    curl_easy_setopt(h, CURLOPT_USERAGENT, "farvoxels");
    curl_easy_setopt(h, CURLOPT_WRITEFUNCTION, onData);
    curl_easy_setopt(h, CURLOPT_WRITEDATA, &sink);
    Headers headers;
    curl_easy_setopt(h, CURLOPT_HEADERFUNCTION, onHeader);
    curl_easy_setopt(h, CURLOPT_HEADERDATA, &headers);
    curl_easy_setopt(h, CURLOPT_ERRORBUFFER, curlError);
    Progress progress{&mEpoch, epoch};
    curl_easy_setopt(h, CURLOPT_NOPROGRESS, 0L);
    curl_easy_setopt(h, CURLOPT_XFERINFOFUNCTION, onProgress);
    curl_easy_setopt(h, CURLOPT_XFERINFODATA, &progress);
    std::string range;
    if (size) {
      range = std::to_string(offset) + "-" + std::to_string(offset + size - 1);
      curl_easy_setopt(h, CURLOPT_RANGE, range.c_str());
    }
    const CURLcode rc = curl_easy_perform(h);
    long status = 0;
    curl_easy_getinfo(h, CURLINFO_RESPONSE_CODE, &status);
    const bool cutShort = rc == CURLE_WRITE_ERROR && sink.more;  // we ended it: enough bytes, or too many
    // The handle goes back to the pool with its connection, unless the answer may
    // have left bytes on it: a 206 shorter than the range it was asked for says a
    // Content-Length short of what it sent, and what followed was read as the next
    // answer's start ("Received HTTP/0.9"), that node given up for good. (libcurl
    // closes the connection of a transfer that failed or that we ended.)
    struct Handle {
      HttpDataSource* source;
      CURL* h;
      bool keep;
      ~Handle() {
        if (keep) source->give(h);
        else curl_easy_cleanup(h);
      }
    } handle{this, h, rc == CURLE_OK};
    if (rc == CURLE_ABORTED_BY_CALLBACK) return fail("cancelled", false);
    if (rc == CURLE_OUT_OF_MEMORY)  // libcurl's word for a response header over its 100 KB (before 8.6)
      return fail("the server's answer could not be read (libcurl: out of memory; a header too large?)", false);
#if LIBCURL_VERSION_NUM >= 0x080600
    if (rc == CURLE_TOO_LARGE) return fail("the server's answer could not be read (a header too large)", false);
#endif
    if (rc != CURLE_OK && !cutShort)  // the network's (refused, reset, timed out): it may answer later
      return fail(curlError[0] ? curlError : curl_easy_strerror(rc),
                  rc != CURLE_URL_MALFORMAT && rc != CURLE_UNSUPPORTED_PROTOCOL && rc != CURLE_TOO_MANY_REDIRECTS);
    if (status == 404 || status == 410) return fail("no such file on the server (HTTP " + std::to_string(status) + ")", false);
    if (status == 401 || status == 403)
      return fail("the server refuses it (HTTP " + std::to_string(status) + "; credentials go in the URL, user:password@host)", false);
    if (status == 416)
      return fail("byte " + std::to_string(offset) + ": unexpected end of file (the server has no bytes " + range + " of it, HTTP 416)",
                  false);
    if (status == 408 || status == 429) return fail("the server asks to be asked later (HTTP " + std::to_string(status) + ")", true);
    if (status >= 500) return fail("the server failed (HTTP " + std::to_string(status) + ")", true);
    if (!headers.contentEncoding.empty() && !equalsIgnoringCase(headers.contentEncoding, "identity"))
      return fail("the server sent it encoded (Content-Encoding: " + headers.contentEncoding +
                      "), not as the file's bytes, which ranges are read from; serve the forest's files as they are",
                  false);
    if (size) {
      // A ranged read: 206 with exactly the bytes asked for. A server that ignores
      // ranges answers 200 with the whole file, which serves a read from its start
      // (the rest is not downloaded) but no other.
      if (status == 200 && offset != 0)
        return fail("the server does not answer byte-range requests (HTTP Range), which streaming needs", false);
      if (status != 206 && status != 200) return fail("HTTP " + std::to_string(status), false);
      std::uint64_t end = 0;
      if (status == 206) {
        if (headers.contentRange.empty()) return fail("the server answered 206 without a Content-Range", false);
        if (const std::string why = rangeProblem(headers.contentRange, offset, size, &end); !why.empty()) return fail(why, false);
      }
      if (end && out.size() == end - offset)  // the file ends inside the range
        return fail("byte " + std::to_string(end) + ": unexpected end of file (the server's is " + std::to_string(end) + " bytes)",
                    false);
      if (out.size() != size) {
        handle.keep = handle.keep && !(status == 206 && out.size() < size);
        // A whole answer of the wrong length is the server's way (a wrong
        // Content-Length): asked again it gives the same. A dropped connection is a
        // libcurl error above, and tried again.
        return fail("the server sent " + std::to_string(out.size()) + " of the " + std::to_string(size) + " bytes asked for (" +
                        range + ")" + (sink.more ? " or more" : ""),
                    false);
      }
      return true;
    }
    if (status != 200) return fail("HTTP " + std::to_string(status), false);
    if (sink.more) return fail("more than " + std::to_string(limit) + " bytes, more than such a file can be", false);
    return true;
  }

  CURL* take() {
    {
      std::lock_guard<std::mutex> lock(mMutex);
      if (!mIdle.empty()) {
        CURL* h = mIdle.back();
        mIdle.pop_back();
        return h;
      }
    }
    return curl_easy_init();
  }
  void give(CURL* h) {
    // Options only (they point into the finished request's frame); its live
    // connection stays for reuse.
    curl_easy_reset(h);
    std::lock_guard<std::mutex> lock(mMutex);
    mIdle.push_back(h);
  }

  // Each transfer aborts once this moves past the value it started with (cancel()).
  std::atomic<std::uint64_t> mEpoch{0};
  struct Progress {
    const std::atomic<std::uint64_t>* epoch;
    std::uint64_t started;
  };
  static int onProgress(void* user, curl_off_t, curl_off_t, curl_off_t, curl_off_t) {
    const auto* p = static_cast<const Progress*>(user);
    return p->epoch->load() != p->started ? 1 : 0;
  }

  std::string mUrl, mShown;
  std::mutex mMutex;
  std::vector<CURL*> mIdle;
};

}  // namespace

std::unique_ptr<DataSource> openHttpDataSource(const std::string& url) {
  // The forest's files are found by appending their names to the URL.
  if (url.find_first_of("?#") != std::string::npos)
    throw errorInFile(redacted(url), "a forest's URL names its directory: a query or fragment (? or #) cannot be carried to its files");
  return std::make_unique<HttpDataSource>(url);
}

}  // namespace fv
