// A robust filter over a stream of distances: the median of the last N accepted values.
// One wrong frame (a mis-detection, a passing train) moves a median by at most one rank,
// where it would drag a mean or a Kalman filter without a gate.
#pragma once

#include <cstddef>
#include <deque>
#include <optional>

namespace divcam::rails {

class MedianFilter {
 public:
  explicit MedianFilter(std::size_t window = 9);

  // Adds a value and returns the median of the window.
  double add(double value);
  std::optional<double> value() const;  // std::nullopt before the first add
  std::size_t size() const { return values_.size(); }
  void clear() { values_.clear(); }

 private:
  std::size_t window_;
  std::deque<double> values_;
};

}  // namespace divcam::rails
