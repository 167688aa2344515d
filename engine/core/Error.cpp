#include <fv/core/Error.h>

#include <cerrno>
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
  return what;
}

}  // namespace fv
