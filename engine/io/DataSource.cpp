#include <fv/io/DataSource.h>

#include <algorithm>
#include <cctype>

namespace fv {

bool isRemoteLocation(const std::string& location) {
  const auto startsWith = [&](const char* scheme) {
    const std::size_t n = std::char_traits<char>::length(scheme);
    return location.size() > n && std::equal(scheme, scheme + n, location.begin(), [](char a, char b) {
             return a == std::tolower(static_cast<unsigned char>(b));
           });
  };
  return startsWith("http://") || startsWith("https://");
}

std::unique_ptr<DataSource> openDataSource(const std::string& location) {
  return isRemoteLocation(location) ? openHttpDataSource(location) : openLocalDataSource(location);
}

}  // namespace fv
