#pragma once
// What every executable's command line shares: number checks and the parse itself.
// Header-only, for the executables (they link CLI11; the engine does not).
//
// CLI11's Range, PositiveNumber and NonNegativeNumber compare, and every comparison
// with NaN is false, so `nan` passed them all: `fv-gen --degenerate nan` then looped
// forever, `farvoxels --headless --fps nan` asked for 2^63 frames, `fv-build
// --theta-max nan` reached an Embree assertion. Their messages also printed an open
// bound as DBL_MAX's 309 digits. parse() therefore gives every floating-point option
// a finiteness check, and the checks here print their bounds as a person writes them.

#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <sstream>
#include <string>

namespace fv::cli {

namespace detail {

inline bool toDouble(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end && *end == '\0';
}

inline std::string number(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

// lo and hi may be infinite (no bound); open: lo itself is out.
inline CLI::Validator bounded(double lo, bool open, double hi) {
  const bool hasLo = std::isfinite(lo), hasHi = std::isfinite(hi);
  std::string want;
  if (hasLo && hasHi) want = "a number from " + number(lo) + " to " + number(hi);
  else if (hasLo) want = (open ? "a number above " : "a number of at least ") + number(lo);
  else if (hasHi) want = "a number of at most " + number(hi);
  else want = "a finite number";
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        double v = 0.0;
        if (!toDouble(s, v) || !std::isfinite(v) || v < lo || (open && v == lo) || v > hi)
          return "'" + s + "' is not " + want;
        return {};
      },
      want);
}

}  // namespace detail

constexpr double kNoBound = std::numeric_limits<double>::infinity();

// A finite number from lo to hi, both included.
inline CLI::Validator range(double lo, double hi) { return detail::bounded(lo, false, hi); }
// A finite number above 0.
inline CLI::Validator positive() { return detail::bounded(0.0, true, kNoBound); }
// A finite number of at least 0.
inline CLI::Validator nonNegative() { return detail::bounded(0.0, false, kNoBound); }
// Any finite number.
inline CLI::Validator finite() { return detail::bounded(-kNoBound, false, kNoBound); }

// An integer from 0 to 2^64 - 1 in decimal digits (a seed): CLI11 read "-1" as
// 2^64 - 1 and saturated anything larger to it, silently.
inline CLI::Validator unsigned64() {
  const std::string want = "an integer from 0 to 18446744073709551615";
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        std::uint64_t v = 0;
        const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
        if (s.empty() || ec != std::errc() || end != s.data() + s.size()) return "'" + s + "' is not " + want;
        return {};
      },
      want);
}

// An integer option's value written as numbers are elsewhere, "1e6" or "2.5e5", as
// its digits (CLI11 read no exponent, and said "Value 1e6 not in range 256 to
// 268435456", as it did of "abc"), and digits with leading zeros as decimal (CLI11
// read "01000" as octal, 512). The digits are worked out as text, so exact at any
// size (a double is not beyond 2^53). A fraction, a word or a blank is "not an
// integer"; hexadecimal ("0x10") goes to CLI11 as it came.
inline CLI::Validator integerDigits() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        const std::string notInteger = "'" + s + "' is not an integer";
        const std::size_t first = !s.empty() && (s[0] == '-' || s[0] == '+') ? 1 : 0;
        if (s.compare(first, 2, "0x") == 0 || s.compare(first, 2, "0X") == 0) return {};
        const std::size_t e = s.find_first_of("eE", first);
        std::string mantissa = s.substr(first, e == std::string::npos ? std::string::npos : e - first);
        long exponent = 0;
        if (e != std::string::npos) {
          const char* from = s.c_str() + e + 1;
          if (*from == '+') ++from;  // from_chars takes no '+'
          const auto [end, ec] = std::from_chars(from, s.c_str() + s.size(), exponent);
          if (from == s.c_str() + s.size() || ec != std::errc() || end != s.c_str() + s.size()) return notInteger;
        }
        const std::size_t point = mantissa.find('.');
        std::string digits = mantissa.substr(0, point), fraction;
        if (point != std::string::npos) fraction = mantissa.substr(point + 1);
        if (digits.empty() && fraction.empty()) return notInteger;
        if ((digits + fraction).find_first_not_of("0123456789") != std::string::npos) return notInteger;
        if (exponent > 40) return "'" + s + "' is out of range";
        // Move the point by the exponent: digits.fraction x 10^exponent.
        for (; exponent > 0; --exponent) {
          digits += fraction.empty() ? '0' : fraction[0];
          if (!fraction.empty()) fraction.erase(0, 1);
        }
        for (; exponent < 0 && !digits.empty(); ++exponent) {
          fraction.insert(0, 1, digits.back());
          digits.pop_back();
        }
        if (fraction.find_first_not_of('0') != std::string::npos) return notInteger;
        digits.erase(0, std::min(digits.find_first_not_of('0'), digits.size()));
        s = (first && s[0] == '-' ? "-" : "") + (digits.empty() ? "0" : digits);  // "+" too: from_chars takes none
        return {};
      },
      "");
}

// Parses argv. --help prints and gives 0; an argument error is one line on stderr,
// "TOOL: error: what" as every other error of the tools, and exit status 1 (CLI11's
// own are two lines and statuses from 100). Returns the status to exit with, or
// nothing when the run goes on.
inline std::optional<int> parse(CLI::App& app, int argc, char** argv, const char* tool) {
  for (CLI::Option* o : app.get_options()) {
    const std::string type = o->get_type_name();  // "INT:INT in [256 - 268435456]": the type, then its checks
    if (type.find("FLOAT") != std::string::npos) o->check(finite());
    else if (const std::string own = type.substr(0, type.find(':')); own == "INT" || own == "UINT") o->transform(integerDigits());
  }
  // An empty value is never meant: `--json ''` wrote nothing without a word, `--out ''`
  // wrote into the current directory. CLI11 reads `--report=` as no value and takes
  // the next argument for it (`--report= -q` wrote a report named "-q").
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--") break;
    if (a.size() > 3 && a.rfind("--", 0) == 0 && a.back() == '=') {
      std::fprintf(stderr, "%s: error: %s: the value is empty\n", tool, a.substr(0, a.size() - 1).c_str());
      return 1;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    for (char& c : what)
      if (c == '\n') c = ' ';
    std::fprintf(stderr, "%s: error: %s\n", tool, what.c_str());
    return 1;
  }
  for (const CLI::Option* o : app.get_options())
    if (o->count() > 0)
      for (const std::string& v : o->results())
        if (v.empty() && o->get_type_size_min() > 0) {
          std::fprintf(stderr, "%s: error: %s: the value is empty\n", tool, o->get_name().c_str());
          return 1;
        }
  return std::nullopt;
}

// Runs a tool's body: an exception that escapes it is one line on stderr, "TOOL:
// error: what", and status 1 (not std::terminate's two lines and an abort).
template <class Body>
int guarded(const char* tool, Body&& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", tool, e.what());
    return 1;
  }
}

}  // namespace fv::cli
