#include <fv/core/Error.h>

#include <fv/core/Text.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace fv {

Error errorAtByte(const std::string& file, std::uint64_t offset, const std::string& what) {
  return Error(file + ": byte " + std::to_string(offset) + ": " + what);
}

Error errorAtLine(const std::string& file, std::uint64_t line, const std::string& what) {
  return Error(file + ": line " + std::to_string(line) + ": " + what);
}

Error errorInFile(const std::string& file, const std::string& what) { return Error(file + ": " + what); }

std::string lastSystemError() { return std::strerror(errno); }

std::string plainJsonError(std::string what) {
  if (what.rfind("[json.exception.", 0) == 0) {
    const std::size_t end = what.find("] ");
    if (end != std::string::npos) what.erase(0, end + 2);
  }
  for (const char* jargon : {"parse error at ", "syntax error while parsing value - ", "syntax error while parsing object key - ",
                             "syntax error while parsing object separator - ", "syntax error while parsing object - ",
                             "syntax error while parsing array - "}) {
    const std::size_t at = what.find(jargon);
    if (at != std::string::npos) what.erase(at, std::char_traits<char>::length(jargon));
  }
  // The parser quotes what it last read, bytes of a damaged file included.
  return printable(what);
}

std::string printable(std::string_view text) {
  std::string shown;
  for (std::size_t i = 0; i < text.size();) {
    const auto b = static_cast<unsigned char>(text[i]);
    std::size_t n = utf8SequenceLength(text, i);
    if (n == 1 && (b < 0x20 || b == 0x7F)) n = 0;
    if (n == 0) {
      char hex[5];
      std::snprintf(hex, sizeof hex, "\\x%02X", b);
      shown += hex;
      ++i;
    } else {
      shown.append(text, i, n);
      i += n;
    }
  }
  return shown;
}

}  // namespace fv
