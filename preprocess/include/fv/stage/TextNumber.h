#pragma once
// Numbers and tokens of the text formats (OBJ, ASCII STL), as their readers parse
// them and as their error messages show them.

#include <fv/core/Error.h>

#include <charconv>
#include <cstdlib>
#include <string>
#include <string_view>

namespace fv {

// A number with an optional '+', nan and inf; false when `t` is not one. Out of
// range is not an error: overflow becomes infinity (a triangle the stager drops).
inline bool parseTextNumber(std::string_view t, double* v) {
  if (t.empty()) return false;
  const char* first = t.data() + (t[0] == '+' ? 1 : 0);  // from_chars takes no '+'
  const auto [end, ec] = std::from_chars(first, t.data() + t.size(), *v);
  if (ec == std::errc() && end == t.data() + t.size()) return true;
  const std::string s(t);
  char* stop = nullptr;
  *v = std::strtod(s.c_str(), &stop);
  return stop == s.c_str() + s.size();
}

// A token as an error message shows it: at most 40 bytes, printable (Error.h).
inline std::string shownToken(std::string_view t) {
  return printable(t.substr(0, 40)) + (t.size() > 40 ? "..." : "");
}

}  // namespace fv
