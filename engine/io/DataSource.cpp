#include <fv/io/DataSource.h>

#include <fv/core/Error.h>
#include <fv/core/Text.h>

#include <cctype>

namespace fv {

bool isRemoteLocation(const std::string& location) {
  const auto startsWith = [&](std::string_view scheme) {
    return location.size() > scheme.size() && startsWithIgnoringCase(location, scheme);
  };
  return startsWith("http://") || startsWith("https://");
}

bool isUrl(const std::string& location) {
  const std::size_t colon = location.find("://");
  if (colon == std::string::npos || colon == 0 || !std::isalpha(static_cast<unsigned char>(location[0]))) return false;
  for (std::size_t i = 0; i < colon; ++i) {
    const char c = location[i];
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '+' && c != '-' && c != '.') return false;
  }
  return true;
}

std::unique_ptr<DataSource> openDataSource(const std::string& location) {
  if (isUrl(location) && !isRemoteLocation(location))
    throw errorInFile(location, "a URL of a scheme not read here: forests are read from a directory or over http:// or https://");
  return isRemoteLocation(location) ? openHttpDataSource(location) : openLocalDataSource(location);
}

}  // namespace fv
