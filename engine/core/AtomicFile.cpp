#include <fv/core/AtomicFile.h>

#include <fv/core/Error.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

namespace fv {
namespace {

// A symbolic link at the output names where the file goes: its target is written,
// as a shell's `>` writes it, rather than the link replaced by a file (the user's
// link was lost that way). Followed hop by hop, so a dangling link's target is
// created too.
std::filesystem::path followLinks(const std::filesystem::path& given) {
  std::filesystem::path p = given;
  std::error_code ec;
  for (int hop = 0; std::filesystem::is_symlink(std::filesystem::symlink_status(p, ec)); ++hop) {
    // A loop (a -> b -> a) would otherwise have a link of it replaced, one never named.
    if (hop == 40) throw errorInFile(given.string(), "cannot create: too many levels of symbolic links");
    const std::filesystem::path to = std::filesystem::read_symlink(p, ec);
    if (ec) throw errorInFile(given.string(), "cannot follow the symbolic link: " + ec.message());
    p = to.is_absolute() ? to : p.parent_path() / to;
  }
  return p;
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path path, std::size_t bufferBytes)
    : mPath(followLinks(path)), mBufferCapacity(bufferBytes) {
  // Messages name the path given, and the file written where a link led there.
  mName = mPath == path ? path.string() : path.string() + " (a link to " + mPath.string() + ")";
  mTempPath = mPath;
  mTempPath += ".tmp-" + std::to_string(::getpid());
  // An unnamed file in the output's directory, named only at commit(): a process
  // killed while writing (fv-gen's minutes of OBJ, a Ctrl-C'd fv-build --stage-only)
  // leaves nothing behind, not even a temporary. Linking it needs /proc (or a
  // privilege); where either is missing, or the file system has no O_TMPFILE, the
  // temporary is named from the start, as before.
  // The temporary's name is made here either way, and unlinked when unnamed: what
  // only naming finds wrong (a name too long, a stale temporary, no room for the
  // entry) is an error now, before the work, not at commit() (fv-build --report
  // failed that way after its forest had replaced the old one). Its mode, with the
  // umask applied, is the unnamed file's too (older kernels applied none to it).
  const int named = ::open(mTempPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (named < 0) throw errorInFile(mName, "cannot create: " + lastSystemError());
  const std::filesystem::path dir = mPath.parent_path().empty() ? std::filesystem::path(".") : mPath.parent_path();
  if (::access("/proc/self/fd", X_OK) == 0) mFd = ::open(dir.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0644);
  mUnnamed = mFd >= 0;
  if (mUnnamed) {
    struct stat st {};
    if (::fstat(named, &st) == 0) ::fchmod(mFd, st.st_mode & 07777);
    ::close(named);
    ::unlink(mTempPath.c_str());
  } else {
    mFd = named;
  }
  mBuffer.reserve(mBufferCapacity);
}

AtomicFile::~AtomicFile() {
  if (mFd >= 0) ::close(mFd);
  if (!mCommitted && (!mUnnamed || mLinked)) ::unlink(mTempPath.c_str());
}

void AtomicFile::write(const void* data, std::size_t bytes) {
  const char* p = static_cast<const char*>(data);
  if (mBuffer.size() + bytes > mBufferCapacity) flush();
  if (bytes >= mBufferCapacity) {
    // Large writes bypass the buffer.
    std::size_t done = 0;
    while (done < bytes) {
      const ssize_t n = ::write(mFd, p + done, bytes - done);
      if (n < 0) throw errorInFile(mName, "write failed: " + lastSystemError());
      done += static_cast<std::size_t>(n);
    }
  } else {
    mBuffer.append(p, bytes);
  }
  mWritten += bytes;
}

void AtomicFile::flush() {
  std::size_t done = 0;
  while (done < mBuffer.size()) {
    const ssize_t n = ::write(mFd, mBuffer.data() + done, mBuffer.size() - done);
    if (n < 0) throw errorInFile(mName, "write failed: " + lastSystemError());
    done += static_cast<std::size_t>(n);
  }
  mBuffer.clear();
}

void AtomicFile::writeAt(std::uint64_t offset, const void* data, std::size_t bytes) {
  flush();
  const char* p = static_cast<const char*>(data);
  std::size_t done = 0;
  while (done < bytes) {
    const ssize_t n = ::pwrite(mFd, p + done, bytes - done, static_cast<off_t>(offset + done));
    if (n < 0) throw errorInFile(mName, "write failed: " + lastSystemError());
    done += static_cast<std::size_t>(n);
  }
}

void AtomicFile::commit() {
  flush();
  if (::fsync(mFd) != 0) throw errorInFile(mName, "fsync failed: " + lastSystemError());
  if (mUnnamed) {
    // Named as the temporary first: linkat will not replace a file, rename will.
    ::unlink(mTempPath.c_str());  // one a killed run of the same pid left
    const std::string self = "/proc/self/fd/" + std::to_string(mFd);
    if (::linkat(AT_FDCWD, self.c_str(), AT_FDCWD, mTempPath.c_str(), AT_SYMLINK_FOLLOW) != 0) {
      const std::string why = lastSystemError();  // the second try's would hide it
      if (::linkat(mFd, "", AT_FDCWD, mTempPath.c_str(), AT_EMPTY_PATH) != 0)
        throw errorInFile(mName, "cannot name the written file: " + why);
    }
    mLinked = true;
  }
  ::close(mFd);
  mFd = -1;
  if (std::rename(mTempPath.c_str(), mPath.c_str()) != 0)
    throw errorInFile(mName, "cannot rename into place: " + lastSystemError());
  mCommitted = true;
}

void writeFileAtomically(const std::filesystem::path& path, const std::string& contents) {
  AtomicFile f(path, 1u << 16);
  f.write(contents.data(), contents.size());
  f.commit();
}

void checkOutputFile(const std::filesystem::path& path) {
  if (path.empty()) throw Error("an output path is empty");
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw errorInFile(path.string(), "is a directory, not a file to write");
  const std::filesystem::path dir = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  if (!std::filesystem::is_directory(dir, ec)) throw errorInFile(path.string(), "its directory does not exist");
}

}  // namespace fv
