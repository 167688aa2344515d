#pragma once
// Sequential reading of a file (or a memory block, for fuzzing) through one buffer,
// with the absolute byte offset and text line always known for error messages.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace fv {

class BufferedReader {
 public:
  static constexpr std::size_t kMaxPeek = 1u << 16;

  explicit BufferedReader(const std::filesystem::path& path, std::size_t bufferBytes = 1u << 20);
  BufferedReader(const void* data, std::size_t size, std::string name);
  ~BufferedReader();
  BufferedReader(const BufferedReader&) = delete;
  BufferedReader& operator=(const BufferedReader&) = delete;

  const std::string& name() const { return mName; }
  std::uint64_t size() const { return mSize; }
  std::uint64_t offset() const { return mBufferStart + mPos; }
  std::uint64_t remaining() const { return mSize - offset(); }
  bool atEnd() const { return offset() >= mSize; }
  // 1-based line of the cursor, counted by the text helpers below.
  std::uint64_t line() const { return mLine; }

  // At least n (<= kMaxPeek) contiguous bytes at the cursor, or nullptr if the input
  // ends first.
  const std::uint8_t* peek(std::size_t n);
  void advance(std::size_t n) { mPos += n; }
  // Moves to an absolute offset; `line` is what line() reports there.
  void seek(std::uint64_t offset, std::uint64_t line);

  // Text: the next line without its terminator ("\n" or "\r\n", or "\r" alone with
  // setLoneCrEndsLine); false at the end.
  // Lines longer than maxLength are an error (thrown as fv::Error).
  bool readLine(std::string& out, std::size_t maxLength = 4096);
  // Text: the next whitespace-separated token (<= 255 bytes); empty at the end.
  std::string_view nextToken();
  // Whether nextToken() takes NUL and ^Z (DOS's end-of-file mark) for white space:
  // padding some writers leave at a text file's end.
  void setPaddingIsBlank(bool on) { mPaddingIsBlank = on; }
  // Whether readLine() also ends a line at a CR alone (old Macs' text files), and
  // counts it as one.
  void setLoneCrEndsLine(bool on) { mLoneCrEndsLine = on; }

 private:
  void refill();

  std::string mName;
  int mFd = -1;
  const std::uint8_t* mMemory = nullptr;  // memory mode: the whole input
  std::vector<std::uint8_t> mStorage;
  const std::uint8_t* mBuffer = nullptr;
  std::size_t mFill = 0;   // valid bytes in mBuffer
  std::size_t mPos = 0;    // cursor within mBuffer
  std::uint64_t mBufferStart = 0;
  std::uint64_t mSize = 0;
  std::uint64_t mLine = 1;
  char mToken[256];
  bool mPaddingIsBlank = false;
  bool mLoneCrEndsLine = false;
};

}  // namespace fv
