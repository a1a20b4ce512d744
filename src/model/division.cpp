#include "divcam/model/division.hpp"

#include <cmath>
#include <string>

#include "divcam/core/error.hpp"

namespace divcam::model {
namespace {

// Relative distance to the singularity below which Eq. 3 is treated as undefined: the
// result would exceed any representable scene coordinate meaningfully.
constexpr double kSingularEps = 1e-12;

void check_sizes(std::size_t in, std::size_t out, std::size_t valid) {
  if (in != out || in != valid) {
    throw Error("division model batch: spans must have equal sizes, got input " +
                std::to_string(in) + ", output " + std::to_string(out) + ", valid " +
                std::to_string(valid));
  }
}

// Applies a point map to a batch: out[i] written where valid[i] is 1, left untouched
// otherwise; returns the number of valid points.
template <typename PointMap>
std::size_t map_batch(std::span<const Vec2> in, std::span<Vec2> out, std::span<std::uint8_t> valid,
                      PointMap map) {
  check_sizes(in.size(), out.size(), valid.size());
  std::size_t count = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const std::optional<Vec2> mapped = map(in[i]);
    valid[i] = mapped.has_value();
    if (mapped) {
      out[i] = *mapped;
      ++count;
    }
  }
  return count;
}

}  // namespace

DivisionModel::DivisionModel(double alpha) : alpha_(alpha) {
  if (!std::isfinite(alpha)) {
    throw Error("division model: alpha must be a finite number, got " + std::to_string(alpha));
  }
}

bool DivisionModel::undistort_is_invertible_at(const Vec2& x) const {
  const double s = alpha_ * x.squaredNorm();
  return x.allFinite() && 1.0 + s > 0.0 && s <= 1.0;
}

std::optional<double> DivisionModel::undistort_factor(double x_squared) const {
  const double denominator = 1.0 + alpha_ * x_squared;  // Eq. 3
  if (!(std::abs(denominator) > kSingularEps)) return std::nullopt;  // on C_alpha (Sec. 4.7)
  return 1.0 / denominator;
}

std::optional<double> DivisionModel::distort_factor(double xi_squared) const {
  const double radicand = 0.25 - alpha_ * xi_squared;  // Eq. 6
  if (!(radicand >= 0.0) || !std::isfinite(radicand)) return std::nullopt;
  return 1.0 / (0.5 + std::sqrt(radicand));
}

std::optional<Vec2> DivisionModel::undistort(const Vec2& x) const {
  if (!x.allFinite()) return std::nullopt;
  const auto factor = undistort_factor(x.squaredNorm());
  if (!factor) return std::nullopt;
  return x * *factor;
}

std::optional<Vec2> DivisionModel::distort(const Vec2& xi) const {
  if (!xi.allFinite()) return std::nullopt;
  const auto factor = distort_factor(xi.squaredNorm());
  if (!factor) return std::nullopt;
  return xi * *factor;
}

std::size_t DivisionModel::undistort(std::span<const Vec2> x, std::span<Vec2> xi,
                                     std::span<std::uint8_t> valid) const {
  return map_batch(x, xi, valid, [this](const Vec2& p) { return undistort(p); });
}

std::size_t DivisionModel::distort(std::span<const Vec2> xi, std::span<Vec2> x,
                                   std::span<std::uint8_t> valid) const {
  return map_batch(xi, x, valid, [this](const Vec2& p) { return distort(p); });
}

}  // namespace divcam::model
