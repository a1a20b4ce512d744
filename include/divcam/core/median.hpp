// The median of a handful of values (a rail's head widths, a board's tag sides, the votes
// for a lens) by std::nth_element, without sorting them all.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace divcam {

// For an even count the upper of the two middle values, so the result is one of the values.
// Reorders `values`, which must not be empty.
template <typename T>
T upper_median(std::vector<T>& values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

}  // namespace divcam
