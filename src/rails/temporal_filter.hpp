// A robust filter over a stream of distances: the median of the last N accepted values.
// One wrong frame (a mis-detection, a passing train) moves a median by at most one rank,
// where it would drag a mean or a Kalman filter without a gate. The window is a ring of
// fixed size, so adding a value allocates nothing.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

namespace divcam::rails {

class MedianFilter {
 public:
  explicit MedianFilter(std::size_t window = 9);

  // Adds a value and returns the median of the window.
  double add(double value);
  std::optional<double> value() const;  // std::nullopt before the first add
  std::size_t size() const { return size_; }
  void clear() { size_ = next_ = 0; }

 private:
  std::vector<double> values_;  // the ring, values_.size() = window
  std::size_t size_ = 0, next_ = 0;
  mutable std::vector<double> sorted_;  // value()'s work buffer
};

}  // namespace divcam::rails
