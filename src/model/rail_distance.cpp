#include "divcam/model/rail_distance.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "divcam/core/error.hpp"
#include "divcam/model/cross_ratio.hpp"

namespace divcam::model {
namespace {

void check_gauge(double gauge) {
  if (!std::isfinite(gauge) || !(gauge > 0.0)) {
    throw Error("rail distance (Eq. 28): the gauge must be a finite length > 0, got " +
                std::to_string(gauge));
  }
}

// Below this sine of their projective angle two rail circles count as one.
constexpr double kSameCircle = 1e-12;

bool any_two_coincide(const std::array<Vec3, 4>& m) {
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j)
      if (!(m[i].normalized().cross(m[j].normalized()).norm() > kSameCircle)) return true;
  return false;
}

// Eq. 27-28, and the cross-ratio behind them for the propagation.
RailDistance evaluate(const std::array<Vec3, 4>& m, double gauge, std::optional<CrossRatio>& ratio) {
  RailDistance result;
  ratio = cross_ratio(m[0], m[3], m[2], m[1]);  // q = (m1, m4; m3, m2), Eq. 27
  // Four distinct rails: a shared circle would give q = 0, 1 or infinity by coincidence.
  if (ratio && any_two_coincide(m)) ratio.reset();
  if (!ratio) return result;
  result.q = ratio->value;
  result.collinearity = ratio->collinearity;
  if (!(ratio->value > 0.0)) {
    result.status = RailDistance::Status::non_positive_q;
    return result;
  }
  result.status = RailDistance::Status::ok;
  result.distance = std::sqrt(ratio->value) * gauge;  // Eq. 28
  return result;
}

}  // namespace

const char* to_string(RailDistance::Status status) {
  switch (status) {
    case RailDistance::Status::ok:
      return "ok";
    case RailDistance::Status::degenerate:
      return "degenerate rail circles (a center is zero or not finite, or two coincide)";
    case RailDistance::Status::non_positive_q:
      return "cross-ratio q <= 0 (rails not in order across the tracks, or too noisy)";
  }
  return "unknown rail distance status";
}

RailDistance rail_distance(const std::array<Vec3, 4>& centers, double gauge) {
  check_gauge(gauge);
  std::optional<CrossRatio> ratio;
  return evaluate(centers, gauge, ratio);
}

RailDistance rail_distance(const std::array<Vec3, 4>& centers, const std::array<Mat3, 4>& covariances,
                           double gauge) {
  check_gauge(gauge);
  for (int k = 0; k < 4; ++k) {
    if (!covariances[k].allFinite()) {
      throw Error("rail distance: the covariance of center " + std::to_string(k + 1) + " is not finite");
    }
  }
  std::optional<CrossRatio> ratio;
  RailDistance result = evaluate(centers, gauge, ratio);
  if (!result.ok()) return result;
  // The cross-ratio was taken in the order (m1, m4, m3, m2): gradient[j] belongs to
  // center order[j].
  constexpr std::array<int, 4> order{0, 3, 2, 1};
  double variance_q = 0.0;
  for (int j = 0; j < 4; ++j) {
    const Vec3& g = ratio->gradient[j];
    variance_q += g.dot(covariances[order[j]] * g);
  }
  result.sigma = gauge * std::sqrt(std::max(variance_q, 0.0)) / (2.0 * std::sqrt(result.q));
  return result;
}

}  // namespace divcam::model
