#pragma once
// Numbers, blanks and tokens of the text formats (OBJ, ASCII STL and PLY), as their
// readers parse them and as their error messages show them.

#include <fv/core/Error.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace fv {

// White space between tokens; with `padding`, NUL and DOS's end-of-file mark (^Z)
// too, which pad some writers' files (Assimp read past them).
inline bool isTextBlank(unsigned char c, bool padding) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v' || (padding && (c == 0 || c == 0x1a));
}

// A number with an optional '+', nan and inf; false when `t` is not one. Out of
// range is not an error: overflow becomes infinity (a triangle the stager drops).
// MSVC's printf spells them 1.#QNAN, -1.#IND00, 1.#INF and so on; files written so
// are read with NaN (a vertex then drops its triangle, a normal gives way).
inline bool parseTextNumber(std::string_view t, double* v) {
  if (t.empty()) return false;
  const bool plus = t[0] == '+';
  if (plus && (t.size() == 1 || t[1] == '+' || t[1] == '-')) return false;  // "+-1" is no number
  const char* first = t.data() + (plus ? 1 : 0);  // from_chars takes no '+'
  const auto [end, ec] = std::from_chars(first, t.data() + t.size(), *v);
  if (ec == std::errc() && end == t.data() + t.size()) return true;
  const std::size_t sign = t[0] == '-' || plus ? 1 : 0;
  if (const auto hash = t.find(".#"); hash != std::string_view::npos && hash > sign &&
                                      t.substr(sign, hash - sign).find_first_not_of("0123456789") == std::string_view::npos) {
    const std::string_view kind = t.substr(hash + 2);
    const bool negative = t[0] == '-';
    for (const std::string_view k : {"QNAN", "SNAN", "IND", "INF"})
      if (kind.substr(0, k.size()) == k && kind.find_first_not_of("0123456789", k.size()) == std::string_view::npos) {
        *v = k == "INF" ? (negative ? -HUGE_VAL : HUGE_VAL) : std::nan("");
        return true;
      }
  }
  const std::string s(t);
  char* stop = nullptr;
  *v = std::strtod(s.c_str(), &stop);
  return stop == s.c_str() + s.size();
}

// A count or index as read (a double: it may be past any integer type, or infinite),
// as a person writes it.
inline std::string countText(double n) {
  if (std::fabs(n) < 9e15) return std::to_string(static_cast<long long>(n));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", n);
  return buf;
}

// A token as an error message shows it: at most 40 bytes, printable (Error.h).
inline std::string shownToken(std::string_view t) {
  return printable(t.substr(0, 40)) + (t.size() > 40 ? "..." : "");
}

}  // namespace fv
