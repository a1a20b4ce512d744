#include "factor_table.hpp"

#include <algorithm>
#include <cmath>

namespace divcam::remap {

// 4096 intervals keep the interpolation error of the division model near 1e-13 px on a
// 1080p sensor (cubic error ~ h^4 f''''), far below the LUT's 1/256 px quantum.
FactorTable::FactorTable(const RadialMap& lens, double s_max, double tolerance)
    : lens_(lens), intervals_(4096), inverse_step_(intervals_ / std::max(s_max, 1e-12)) {
  const double step = 1.0 / inverse_step_;
  std::vector<std::uint8_t> invalid(static_cast<std::size_t>(intervals_) + 1);
  nodes_.resize(invalid.size());
  for (int k = 0; k <= intervals_; ++k) {
    const auto f = lens.distort_factor(k * step);
    invalid[k] = !f || !std::isfinite(*f);
    nodes_[k] = invalid[k] ? 0.0 : *f;
  }
  exact_.resize(static_cast<std::size_t>(intervals_));
  for (int i = 0; i < intervals_; ++i) {
    const int j = first_node(i);
    bool exact = std::any_of(invalid.begin() + j, invalid.begin() + j + 4, [](std::uint8_t b) { return b != 0; });
    // The cubic's error peaks inside the interval: check three points of it.
    for (double at : {0.25, 0.5, 0.75}) {
      if (exact) break;
      const double s = (i + at) * step;
      const auto f = lens.distort_factor(s);
      exact = !f || !(std::abs((*this)(s) - *f) <= tolerance);
    }
    exact_[i] = exact;
  }
}

}  // namespace divcam::remap
