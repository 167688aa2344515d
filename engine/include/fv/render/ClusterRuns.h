#pragma once
// The runs of consecutive clusters that cluster culling draws: one draw range (a
// leaf's glMultiDrawElements range, a splat-pass descriptor) per run instead of per
// cluster.

#include <cstddef>
#include <cstdint>

namespace fv {

// Calls run(first, last) for every maximal run of clusters [first, last] flagged in
// select[0, n) in which each cluster joins(previous, next) the one before it.
template <typename Joins, typename Run>
void forEachSelectedRun(const std::uint8_t* select, std::size_t n, Joins joins, Run run) {
  for (std::size_t c = 0; c < n; ++c) {
    if (!select[c]) continue;
    const std::size_t first = c;
    while (c + 1 < n && select[c + 1] && joins(c, c + 1)) ++c;
    run(first, c);
  }
}

}  // namespace fv
