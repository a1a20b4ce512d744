// The lens's radial factor x = xi * f(s), s = |xi|^2 (Eq. 6, or Eq. 35), tabulated for the
// LUT build (internal). A 1080p map needs f at two million radii; the table evaluates
// the lens on a few thousand grid nodes and interpolates by cubics in between, checked
// against the lens on every interval: an interval where the cubic is not within
// `tolerance` of f (near the edge of the model's domain, where f has a square-root
// singularity, or next to an invalid node) evaluates the lens itself.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "divcam/remap/radial_map.hpp"

namespace divcam::remap {

class FactorTable {
 public:
  // For s in [0, s_max].
  FactorTable(const RadialMap& lens, double s_max, double tolerance);

  // NaN outside the model's domain (a plain double: an optional in this loop costs a
  // store-forwarding stall per pixel).
  double operator()(double s) const {
    const double t = s * inverse_step_;
    const int i = static_cast<int>(t);
    if (s < 0 || i >= intervals_ || exact_[static_cast<std::size_t>(i)]) return lens_.distort_factor(s).value_or(kNaN);
    const int j = first_node(i);
    const double u = t - j;  // in [0, 3]
    const double* y = nodes_.data() + j;
    // Lagrange cubic through nodes j .. j+3 at offset u.
    const double a = u - 1, b = u - 2, c = u - 3;
    constexpr double sixth = 1.0 / 6;  // a multiplication: a division would cost most of the call
    return (-y[0] * a * b * c + 3 * y[1] * u * b * c - 3 * y[2] * u * a * c + y[3] * u * a * b) * sixth;
  }

 private:
  // The first of the four nodes of interval i: i-1, within [0, intervals-3].
  int first_node(int i) const { return i < 1 ? 0 : i + 2 > intervals_ ? intervals_ - 3 : i - 1; }

  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  const RadialMap& lens_;
  int intervals_;
  double inverse_step_;
  std::vector<double> nodes_;        // f at s = k * step, k = 0 .. intervals
  std::vector<std::uint8_t> exact_;  // per interval: evaluate the lens
};

}  // namespace divcam::remap
