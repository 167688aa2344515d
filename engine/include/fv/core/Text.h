#pragma once
// Case-blind words and file extensions, as the tools and readers compare them
// ("SOLID", ".PLY", "HTTPS://").

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>
#include <string_view>

namespace fv {

inline bool equalsIgnoringCase(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

inline bool startsWithIgnoringCase(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && equalsIgnoringCase(s.substr(0, prefix.size()), prefix);
}

// The extension with its dot, in lower case (".ply"); empty when there is none.
inline std::string lowercaseExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace fv
