#include <fv/io/DataSource.h>

#include <fv/core/Text.h>

namespace fv {

bool isRemoteLocation(const std::string& location) {
  const auto startsWith = [&](std::string_view scheme) {
    return location.size() > scheme.size() && startsWithIgnoringCase(location, scheme);
  };
  return startsWith("http://") || startsWith("https://");
}

std::unique_ptr<DataSource> openDataSource(const std::string& location) {
  return isRemoteLocation(location) ? openHttpDataSource(location) : openLocalDataSource(location);
}

}  // namespace fv
