#pragma once
// Small text inputs (scene files, camera paths) read whole. Only a regular file of at
// most `maxBytes`: `--scene /dev/zero` read for ever, growing by 220 MB a second.

#include <cstdint>
#include <filesystem>
#include <string>

namespace fv {

inline constexpr std::uint64_t kMaxTextInputBytes = 64ull << 20;

// The file's bytes; an error naming the file when it is missing, not a regular file,
// unreadable or larger than maxBytes.
std::string readSmallFile(const std::filesystem::path& path, std::uint64_t maxBytes = kMaxTextInputBytes);
// The size of a regular file; an error naming it when it is missing or not a regular
// file (a FIFO would make a reader wait for a writer for ever, a directory or a
// device has no size to check).
std::uint64_t regularFileSize(const std::filesystem::path& path);

}  // namespace fv
