#include <fv/core/ReadFile.h>

#include <fv/core/Error.h>

#include <fstream>
#include <sstream>

namespace fv {

std::uint64_t regularFileSize(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory)  // a loop of links, a name too long
    throw errorInFile(path.string(), "cannot open: " + ec.message());
  if (ec || !std::filesystem::exists(status)) throw errorInFile(path.string(), "cannot open: no such file");
  if (!std::filesystem::is_regular_file(status)) throw errorInFile(path.string(), "cannot open: not a regular file");
  const std::uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) throw errorInFile(path.string(), "cannot open: " + ec.message());
  return size;
}

std::string readSmallFile(const std::filesystem::path& path, std::uint64_t maxBytes) {
  const std::uint64_t size = regularFileSize(path);
  if (size > maxBytes)
    throw errorInFile(path.string(), std::to_string(size >> 20) + " MB, larger than the " + std::to_string(maxBytes >> 20) +
                                         " MB such a file may be");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw errorInFile(path.string(), "cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace fv
