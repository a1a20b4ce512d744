#include "divcam/core/autocorrelation.hpp"

#include <algorithm>

namespace divcam {

double integrated_autocorrelation_time(std::span<const double> residuals) {
  const std::size_t n = residuals.size();
  if (n < 2) return 1.0;
  double mean = 0.0;
  for (double r : residuals) mean += r;
  mean /= static_cast<double>(n);
  double variance = 0.0;
  for (double r : residuals) variance += (r - mean) * (r - mean);
  if (!(variance > 0.0)) return 1.0;
  const auto rho = [&](std::size_t lag) {
    double c = 0.0;
    for (std::size_t i = 0; i + lag < n; ++i) c += (residuals[i] - mean) * (residuals[i + lag] - mean);
    return c / variance;
  };
  double pairs = 0.0;
  for (std::size_t m = 0; 2 * m + 1 < n / 4; ++m) {
    const double pair = (m == 0 ? 1.0 : rho(2 * m)) + rho(2 * m + 1);
    if (!(pair > 0.0)) break;
    pairs += pair;
  }
  return std::max(1.0, 2.0 * pairs - 1.0);
}

}  // namespace divcam
