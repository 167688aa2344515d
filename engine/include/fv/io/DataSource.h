#pragma once
// The data access layer (paper §5): hides whether a forest's files are local or
// remote. Reads are whole ranges into caller-owned storage; any thread may call.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace fv {

class DataSource {
 public:
  virtual ~DataSource() = default;
  // Where the forest lives ("/data/x.fvf", "http://host/x.fvf"), for messages.
  virtual std::string location() const = 0;
  // Whether the files are on a server (more I/O workers pay: they mostly wait).
  virtual bool remote() const { return false; }
  // Ends the reads in progress now, which then fail (a worker waiting on a silent
  // server would hold up the program's exit for its timeouts); later reads are not
  // affected. Any thread.
  virtual void cancel() {}
  // Reads `size` bytes of `file` (a name inside the forest) at `offset` into `out`.
  // Returns false and sets `error` on any failure, including a short read, and
  // `transient` when the same read may succeed later (a server's 5xx, a dropped
  // connection; never a missing file).
  virtual bool read(const std::string& file, std::uint64_t offset, std::size_t size, std::vector<std::uint8_t>& out,
                    std::string* error, bool* transient = nullptr) = 0;
  // Reads a whole (small) file; false with an error when it is larger than `maxBytes`.
  virtual bool readAll(const std::string& file, std::vector<std::uint8_t>& out, std::string* error,
                       std::uint64_t maxBytes = UINT64_MAX) = 0;
};

// Local files through pread; file descriptors stay open, one per file.
std::unique_ptr<DataSource> openLocalDataSource(const std::string& directory);
// A forest on a web server, `url` its directory ("http://host/models/x.fvf"): every
// read an HTTP Range request, connections kept alive and reused. Any server of
// static files that answers range requests will do. Throws fv::Error for a URL
// with a query or fragment (file names are appended to it).
std::unique_ptr<DataSource> openHttpDataSource(const std::string& url);

// Whether `location` is a URL ("http://", "https://"), not a path.
bool isRemoteLocation(const std::string& location);
// Whether `location` is a URL of any scheme ("ftp://..."): never a path, so never
// resolved against a scene's directory; openDataSource refuses all but HTTP(S).
bool isUrl(const std::string& location);
// The source `location` names: a URL's, else a local directory's.
std::unique_ptr<DataSource> openDataSource(const std::string& location);

}  // namespace fv
