#pragma once
// Output that is never seen half-written: data goes to an unnamed file in PATH's
// directory (O_TMPFILE; "PATH.tmp-PID" where there is none), and only commit()
// names it "PATH.tmp-PID" and renames that over PATH. Destroying an uncommitted
// AtomicFile drops it, so an error, an exception or (unnamed) a kill leaves whatever
// was at PATH untouched and nothing beside it. A PATH that is a symbolic link has
// its target written; the link stays.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace fv {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path, std::size_t bufferBytes = 4u << 20);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const void* data, std::size_t bytes);
  // Overwrites bytes already written (e.g. a header patched at the end); flushes first.
  void writeAt(std::uint64_t offset, const void* data, std::size_t bytes);
  std::uint64_t size() const { return mWritten; }
  const std::filesystem::path& path() const { return mPath; }
  const std::filesystem::path& tempPath() const { return mTempPath; }

  // Flushes, fsyncs and renames the temporary to the final path.
  void commit();

 private:
  void flush();

  std::filesystem::path mPath;  // the file written: the path given, its links followed
  std::string mName;            // for messages
  std::filesystem::path mTempPath;
  int mFd = -1;
  std::string mBuffer;
  std::size_t mBufferCapacity;
  std::uint64_t mWritten = 0;
  bool mCommitted = false;
  bool mUnnamed = false;  // O_TMPFILE: no name until commit()
  bool mLinked = false;   // commit() has named it mTempPath
};

// Writes a whole small file atomically (text or binary).
void writeFileAtomically(const std::filesystem::path& path, const std::string& contents);

// Throws, naming the path, unless a file can be put there: not empty, not a directory,
// in a directory that exists. For the tools to ask before their work, not after it
// (`bench_render --json .` ran the whole bench, then failed to rename).
void checkOutputFile(const std::filesystem::path& path);

}  // namespace fv
