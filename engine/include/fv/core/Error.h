#pragma once
// Errors that reach the user as one line: what failed, where (file, byte offset or
// line), and why. Executables catch fv::Error at main() and exit with status 1.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace fv {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// "FILE: byte OFFSET: WHAT" — for binary input.
[[nodiscard]] Error errorAtByte(const std::string& file, std::uint64_t offset, const std::string& what);
// "FILE: line LINE: WHAT" — for text input.
[[nodiscard]] Error errorAtLine(const std::string& file, std::uint64_t line, const std::string& what);
// "FILE: WHAT" — when no finer position is known.
[[nodiscard]] Error errorInFile(const std::string& file, const std::string& what);

// strerror(errno) of the last failed system call, for messages.
std::string lastSystemError();

// A JSON library's message for a user: without its exception's tag
// ("[json.exception.parse_error.101] parse error at ") and the parser's jargon, so
// "line 1, column 1: unexpected end of input; expected '[', '{', or a literal".
std::string plainJsonError(std::string what);

// `text` as one printable line: control characters and bytes that are not UTF-8 as
// \xNN (a damaged file's bytes quoted in a message).
std::string printable(std::string_view text);

}  // namespace fv
