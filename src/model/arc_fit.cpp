#include "divcam/model/arc_fit.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "divcam/core/error.hpp"
#include "divcam/model/circle.hpp"
#include "divcam/model/homogeneous.hpp"

namespace divcam::model {
namespace {

using Rows = Eigen::Matrix<double, Eigen::Dynamic, 3>;

// Below this ratio of singular values the points leave the line undetermined.
constexpr double kRankTolerance = 1e-12;

void validate(std::span<const Vec2> points, double alpha, std::span<const double> weights) {
  if (points.size() < 3) {
    throw Error("arc fit: needs at least 3 edge points, got " + std::to_string(points.size()));
  }
  if (!std::isfinite(alpha)) throw Error("arc fit: alpha must be finite, got " + std::to_string(alpha));
  if (!weights.empty() && weights.size() != points.size()) {
    throw Error("arc fit: got " + std::to_string(weights.size()) + " weights for " +
                std::to_string(points.size()) + " points (give one per point, or none)");
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) throw Error("arc fit: point " + std::to_string(i) + " is not finite");
    if (!weights.empty() && !(weights[i] >= 0.0 && std::isfinite(weights[i]))) {
      throw Error("arc fit: weight " + std::to_string(i) + " must be finite and >= 0, got " +
                  std::to_string(weights[i]));
    }
  }
}

// The geometric scale of the circle polynomial P = l . (x, 1 + alpha x^2): d = k P with
// k = 2 / (|grad P| + sqrt(B^2 - 4AC)) (signed_distance_to_distorted_line). std::nullopt
// when l's image is no real circle.
std::optional<double> distance_per_power(const Vec3& line, double alpha, const Vec2& x) {
  const double a = alpha * line.z();
  const double discriminant = line.head<2>().squaredNorm() - 4.0 * a * line.z();
  if (!(discriminant > 0.0)) return std::nullopt;
  return 2.0 / ((2.0 * a * x + line.head<2>()).norm() + std::sqrt(discriminant));
}

}  // namespace

std::optional<ArcFit> fit_arc(std::span<const Vec2> points, double alpha, std::span<const double> weights,
                              const ArcFitOptions& options) {
  validate(points, alpha, weights);
  const auto n = static_cast<Eigen::Index>(points.size());
  Rows rows(n, 3);
  Eigen::VectorXd root_weight(n);
  Eigen::Index weighted_points = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    // Eq. 29 as the scene line through the undistorted point (Eq. 13 in Eq. 7).
    rows.row(i) = undistort_homogeneous(points[i], alpha).transpose();
    root_weight(i) = weights.empty() ? 1.0 : std::sqrt(weights[i]);
    if (root_weight(i) > 0.0) ++weighted_points;
  }

  Eigen::VectorXd row_scale = root_weight;
  Eigen::JacobiSVD<Rows> svd;
  Vec3 line;
  for (int pass = 0;; ++pass) {
    svd.compute(row_scale.asDiagonal() * rows, Eigen::ComputeFullV);
    const Vec3 sigma = svd.singularValues();
    if (!(sigma(1) > kRankTolerance * sigma(0))) return std::nullopt;
    line = svd.matrixV().col(2);
    if (pass >= options.reweighting_passes) break;
    // Scale each equation so that its residual is the geometric distance to this arc.
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto k = distance_per_power(line, alpha, points[i]);
      if (!k) return std::nullopt;
      row_scale(i) = root_weight(i) * *k;
    }
  }

  ArcFit fit;
  fit.line = line;
  fit.residuals.resize(points.size());
  double weighted_squares = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto d = signed_distance_to_distorted_line(line, alpha, points[i]);
    if (!d) return std::nullopt;
    fit.residuals[i] = *d;
    weighted_squares += root_weight(i) * root_weight(i) * *d * *d;
  }
  fit.sigma = weighted_points > 2 ? std::sqrt(weighted_squares / static_cast<double>(weighted_points - 2)) : 0.0;

  // First order: the equations' residuals are the distances, each with variance
  // sigma^2 / w_i, so cov(l) = sigma^2 (A^T A)^+ on the plane orthogonal to l.
  const Vec3 singular = svd.singularValues();
  const Mat3& v = svd.matrixV();
  fit.line_covariance = fit.sigma * fit.sigma *
                        (v.col(0) * v.col(0).transpose() / (singular(0) * singular(0)) +
                         v.col(1) * v.col(1).transpose() / (singular(1) * singular(1)));
  const Eigen::DiagonalMatrix<double, 3> to_centre(1.0, 1.0, -2.0 * alpha);  // (n, s) from l
  fit.centre = circle_centre_of_line(line, alpha);
  fit.centre_covariance = to_centre * fit.line_covariance * to_centre;
  return fit;
}

}  // namespace divcam::model
