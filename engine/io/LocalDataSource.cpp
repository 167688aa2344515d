// DataSource over a local directory with pread: no mmap, so a truncated or
// replaced file gives a read error instead of SIGBUS.

#include <fv/io/DataSource.h>

#include <fv/core/Error.h>

#include <fcntl.h>
#include <unistd.h>

#include <mutex>
#include <unordered_map>

namespace fv {
namespace {

class LocalDataSource final : public DataSource {
 public:
  explicit LocalDataSource(std::string dir) : mDir(std::move(dir)) {}
  ~LocalDataSource() override {
    for (auto& [name, fd] : mFds)
      if (fd >= 0) ::close(fd);
  }

  std::string location() const override { return mDir; }

  bool read(const std::string& file, std::uint64_t offset, std::size_t size, std::vector<std::uint8_t>& out,
            std::string* error) override {
    const int fd = descriptor(file, error);
    if (fd < 0) return false;
    out.resize(size);
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::pread(fd, out.data() + done, size - done, static_cast<off_t>(offset + done));
      if (n <= 0) {
        if (error) *error = mDir + "/" + file + ": byte " + std::to_string(offset + done) + ": " +
                            (n == 0 ? std::string("unexpected end of file") : lastSystemError());
        return false;
      }
      done += static_cast<std::size_t>(n);
    }
    return true;
  }

  bool readAll(const std::string& file, std::vector<std::uint8_t>& out, std::string* error) override {
    const int fd = descriptor(file, error);
    if (fd < 0) return false;
    const off_t size = ::lseek(fd, 0, SEEK_END);
    if (size < 0) {
      if (error) *error = mDir + "/" + file + ": " + lastSystemError();
      return false;
    }
    return read(file, 0, static_cast<std::size_t>(size), out, error);
  }

 private:
  int descriptor(const std::string& file, std::string* error) {
    std::lock_guard<std::mutex> lock(mMutex);
    const auto it = mFds.find(file);
    if (it != mFds.end()) return it->second;
    const int fd = ::open((mDir + "/" + file).c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
      if (error) *error = mDir + "/" + file + ": cannot open: " + lastSystemError();
      return -1;
    }
    mFds.emplace(file, fd);
    return fd;
  }

  std::string mDir;
  std::mutex mMutex;
  std::unordered_map<std::string, int> mFds;
};

}  // namespace

std::unique_ptr<DataSource> openLocalDataSource(const std::string& directory) {
  return std::make_unique<LocalDataSource>(directory);
}

}  // namespace fv
