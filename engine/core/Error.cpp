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

}  // namespace fv
