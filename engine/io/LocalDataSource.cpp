// DataSource over a local directory with pread: no mmap, so a truncated or
// replaced file gives a read error instead of SIGBUS.

#include <fv/io/DataSource.h>

#include <fv/core/Error.h>
#include <fv/core/Text.h>
#include <fv/format/ForestManifest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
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
            std::string* error, bool* transient = nullptr) override {
    if (transient) *transient = false;  // a local file that cannot be read stays so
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

  bool readAll(const std::string& file, std::vector<std::uint8_t>& out, std::string* error,
               std::uint64_t maxBytes) override {
    const int fd = descriptor(file, error);
    if (fd < 0) return false;
    const off_t size = ::lseek(fd, 0, SEEK_END);
    if (size < 0) {
      if (error) *error = mDir + "/" + file + ": " + lastSystemError();
      return false;
    }
    if (static_cast<std::uint64_t>(size) > maxBytes) {
      if (error) *error = mDir + "/" + file + ": " + std::to_string(size) + " bytes, more than such a file can be";
      return false;
    }
    return read(file, 0, static_cast<std::size_t>(size), out, error);
  }

 private:
  int descriptor(const std::string& file, std::string* error) {
    std::lock_guard<std::mutex> lock(mMutex);
    const auto it = mFds.find(file);
    if (it != mFds.end()) return it->second;
    // Non-blocking, so that a FIFO in a forest's place does not wait for a writer for
    // ever; only regular files are read (a device such as /dev/zero never ends).
    const int fd = ::open((mDir + "/" + file).c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) {
      if (error) *error = mDir + "/" + file + ": cannot open: " + lastSystemError();
      return -1;
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd);
      if (error) *error = mDir + "/" + file + ": not a regular file";
      return -1;
    }
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);  // a regular file reads as ever
    mFds.emplace(file, fd);
    return fd;
  }

  std::string mDir;
  std::mutex mMutex;
  std::unordered_map<std::string, int> mFds;
};

}  // namespace

std::unique_ptr<DataSource> openLocalDataSource(const std::string& directory) {
  // What a user gives by mistake, said as such: a model file (farvoxels scan.stl),
  // a path that is not there.
  struct stat st {};
  if (::stat(directory.c_str(), &st) != 0) throw errorInFile(directory, "no such forest: " + lastSystemError());
  if (!S_ISDIR(st.st_mode)) {
    const std::filesystem::path p(directory);
    const std::filesystem::path parent = p.parent_path().empty() ? std::filesystem::path(".") : p.parent_path();
    std::error_code ec;
    if (std::filesystem::is_regular_file(parent / kManifestName, ec))  // forest.json, tree-0.dat, ...
      throw errorInFile(directory, "a file of the forest " + parent.string() + ": give the forest's directory");
    const std::string ext = lowercaseExtension(p);
    if (ext == ".json")
      throw errorInFile(directory, "a file, not a forest (the directory fv-build writes); a scene file goes after --scene");
    if (ext == ".png" || ext == ".exr" || ext == ".csv")
      throw errorInFile(directory, "a file, not a forest (the directory fv-build writes)");
    throw errorInFile(directory, "a file, not a forest (the directory fv-build writes); build one from it with: fv-build " +
                                     directory + " -o NAME.fvf");
  }
  return std::make_unique<LocalDataSource>(directory);
}

}  // namespace fv
