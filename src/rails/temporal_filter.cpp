#include "temporal_filter.hpp"

#include <algorithm>
#include <cmath>

#include "divcam/core/error.hpp"

namespace divcam::rails {

MedianFilter::MedianFilter(std::size_t window) {
  if (window == 0) throw Error("the median filter window must hold at least one frame");
  values_.resize(window);
  sorted_.reserve(window);
}

double MedianFilter::add(double value) {
  if (!std::isfinite(value)) throw Error("the median filter accepts finite values only");
  values_[next_] = value;
  next_ = (next_ + 1) % values_.size();
  size_ = std::min(size_ + 1, values_.size());
  return *this->value();
}

std::optional<double> MedianFilter::value() const {
  if (size_ == 0) return std::nullopt;
  // The ring's first size_ entries are its values in some order.
  sorted_.assign(values_.begin(), values_.begin() + static_cast<std::ptrdiff_t>(size_));
  std::sort(sorted_.begin(), sorted_.end());
  const std::size_t n = sorted_.size();
  return n % 2 ? sorted_[n / 2] : 0.5 * (sorted_[n / 2 - 1] + sorted_[n / 2]);
}

}  // namespace divcam::rails
