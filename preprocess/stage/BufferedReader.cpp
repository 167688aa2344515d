#include <fv/stage/BufferedReader.h>

#include <fv/core/Error.h>
#include <fv/stage/TextNumber.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstring>

namespace fv {

BufferedReader::BufferedReader(const std::filesystem::path& path, std::size_t bufferBytes)
    : mName(path.string()), mStorage(bufferBytes < 2 * kMaxPeek ? 2 * kMaxPeek : bufferBytes) {
  // O_NONBLOCK: opening a FIFO would wait for a writer; it is refused just below.
  // (Reads of a regular file never block on it.)
  mFd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (mFd < 0) throw errorInFile(mName, "cannot open: " + lastSystemError());
  struct stat st {};
  if (::fstat(mFd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(mFd);
    mFd = -1;
    throw errorInFile(mName, "not a regular file");
  }
  mSize = static_cast<std::uint64_t>(st.st_size);
  mBuffer = mStorage.data();
  ::posix_fadvise(mFd, 0, 0, POSIX_FADV_SEQUENTIAL);
}

BufferedReader::BufferedReader(const void* data, std::size_t size, std::string name)
    : mName(std::move(name)), mMemory(static_cast<const std::uint8_t*>(data)) {
  mBuffer = mMemory;
  mFill = size;
  mSize = size;
}

BufferedReader::~BufferedReader() {
  if (mFd >= 0) ::close(mFd);
}

void BufferedReader::refill() {
  if (mMemory) return;
  // Keep the unread tail, then read as much as fits after it.
  const std::size_t tail = mFill - mPos;
  std::memmove(mStorage.data(), mStorage.data() + mPos, tail);
  mBufferStart += mPos;
  mPos = 0;
  mFill = tail;
  while (mFill < mStorage.size()) {
    const std::uint64_t at = mBufferStart + mFill;
    if (at >= mSize) break;
    const ssize_t n = ::pread(mFd, mStorage.data() + mFill, mStorage.size() - mFill, static_cast<off_t>(at));
    if (n < 0) throw errorAtByte(mName, at, "read failed: " + lastSystemError());
    if (n == 0) break;
    mFill += static_cast<std::size_t>(n);
  }
}

const std::uint8_t* BufferedReader::peek(std::size_t n) {
  if (mFill - mPos < n) {
    if (n > kMaxPeek) return nullptr;
    refill();
    if (mFill - mPos < n) return nullptr;
  }
  return mBuffer + mPos;
}

void BufferedReader::seek(std::uint64_t offset, std::uint64_t line) {
  mLine = line;
  if (mMemory) {
    mPos = static_cast<std::size_t>(offset < mSize ? offset : mSize);
    return;
  }
  if (offset >= mBufferStart && offset <= mBufferStart + mFill) {
    mPos = static_cast<std::size_t>(offset - mBufferStart);
    return;
  }
  mBufferStart = offset;
  mPos = 0;
  mFill = 0;
}

bool BufferedReader::readLine(std::string& out, std::size_t maxLength) {
  out.clear();
  if (atEnd()) return false;
  for (;;) {
    if (mPos == mFill) {
      refill();
      if (mPos == mFill) break;  // end of input: last line without terminator
    }
    const std::uint8_t* start = mBuffer + mPos;
    const std::size_t avail = mFill - mPos;
    const auto* nl = static_cast<const std::uint8_t*>(std::memchr(start, '\n', avail));
    const auto* cr = mLoneCrEndsLine ? static_cast<const std::uint8_t*>(std::memchr(start, '\r', nl ? static_cast<std::size_t>(nl - start) : avail))
                                     : nullptr;
    const std::uint8_t* end = cr ? cr : nl;
    const std::size_t len = end ? static_cast<std::size_t>(end - start) : avail;
    if (out.size() + len > maxLength) throw errorAtLine(mName, mLine, "line longer than " + std::to_string(maxLength) + " bytes");
    out.append(reinterpret_cast<const char*>(start), len);
    mPos += len;
    if (end) {
      ++mPos;
      if (cr) {  // CRLF, or a CR alone
        if (mPos == mFill) refill();
        if (mPos < mFill && mBuffer[mPos] == '\n') ++mPos;
      }
      break;
    }
  }
  ++mLine;
  if (!out.empty() && out.back() == '\r') out.pop_back();
  return true;
}

std::string_view BufferedReader::nextToken() {
  // Skip white space, counting lines.
  for (;;) {
    if (mPos == mFill) {
      refill();
      if (mPos == mFill) return {};
    }
    const std::uint8_t c = mBuffer[mPos];
    if (c == '\n') ++mLine;
    if (!isTextBlank(c, mPaddingIsBlank)) break;
    ++mPos;
  }
  std::size_t len = 0;
  for (;;) {
    if (mPos == mFill) {
      refill();
      if (mPos == mFill) break;
    }
    const std::uint8_t c = mBuffer[mPos];
    if (isTextBlank(c, mPaddingIsBlank)) break;
    if (len == sizeof mToken) throw errorAtLine(mName, mLine, "token longer than 255 bytes");
    mToken[len++] = static_cast<char>(c);
    ++mPos;
  }
  return {mToken, len};
}

}  // namespace fv
