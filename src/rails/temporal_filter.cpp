#include "divcam/rails/temporal_filter.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "divcam/core/error.hpp"

namespace divcam::rails {

MedianFilter::MedianFilter(std::size_t window) : window_(window) {
  if (window == 0) throw Error("the median filter window must hold at least one frame");
}

double MedianFilter::add(double value) {
  if (!std::isfinite(value)) throw Error("the median filter accepts finite values only");
  values_.push_back(value);
  if (values_.size() > window_) values_.pop_front();
  return *this->value();
}

std::optional<double> MedianFilter::value() const {
  if (values_.empty()) return std::nullopt;
  std::vector<double> sorted(values_.begin(), values_.end());
  std::sort(sorted.begin(), sorted.end());
  const std::size_t n = sorted.size();
  return n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
}

}  // namespace divcam::rails
