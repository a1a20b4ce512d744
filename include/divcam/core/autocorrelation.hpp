// How many independent residuals a sequence of correlated ones is worth.
#pragma once

#include <span>

namespace divcam {

// The integrated autocorrelation time tau = 1 + 2 sum_k rho_k of residuals in their order
// along a curve, summed by Geyer's initial positive sequence (pairs rho_2m + rho_2m+1 while
// positive, lags up to n/4: neighbours from two edges of one feature may alternate). A
// fit's covariance from n such residuals grows by tau (n / tau effective points): edge
// points closer than the blur share pixels, JPEG blocks and texture. At least 1.
double integrated_autocorrelation_time(std::span<const double> residuals);

}  // namespace divcam
