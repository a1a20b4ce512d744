#include "divcam/model/arc_fit.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "divcam/core/error.hpp"
#include "divcam/model/circle.hpp"
#include "divcam/model/homogeneous.hpp"

namespace divcam::model {
namespace {

using Rows = Eigen::Matrix<double, Eigen::Dynamic, 3>;

// Singular value ratios below which the points leave the line undetermined (rank < 2),
// and below which they fit one line exactly (rank 2, no noise to weigh).
constexpr double kRankTolerance = 1e-12;
constexpr double kExactFitTolerance = 1e-14;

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

// min |A l|^2 / (l^T E l) for E = diag(1, 1, -4 alpha), l^T E l = a^2 + b^2 - 4 alpha c^2
// the squared gradient of P on the arc. With A = V S V^T-factored as Y = V S V^T and
// l = Y^-1 u this is max u^T (Y^-1 E Y^-1) u / |u|^2: the top eigenvector.
std::optional<Vec3> solve_constrained(const Eigen::JacobiSVD<Rows>& svd, double alpha) {
  const Vec3 sigma = svd.singularValues();
  const Mat3& v = svd.matrixV();
  if (!(sigma(1) > kRankTolerance * sigma(0))) return std::nullopt;
  if (!(sigma(2) > kExactFitTolerance * sigma(0))) return Vec3(v.col(2));
  const Mat3 y_inverse = v * sigma.cwiseInverse().asDiagonal() * v.transpose();
  const Eigen::DiagonalMatrix<double, 3> e(1.0, 1.0, -4.0 * alpha);
  const Eigen::SelfAdjointEigenSolver<Mat3> eigen(y_inverse * e * y_inverse);
  if (!(eigen.eigenvalues()(2) > 0.0)) return std::nullopt;  // no real circle fits
  return (y_inverse * eigen.eigenvectors().col(2)).normalized();
}

}  // namespace

std::optional<ArcFit> fit_arc(std::span<const Vec2> points, double alpha, std::span<const double> weights) {
  validate(points, alpha, weights);
  const auto n = static_cast<Eigen::Index>(points.size());
  Rows rows(n, 3);
  Eigen::VectorXd root_weight(n);
  Eigen::Index weighted_points = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    // Eq. 29 as the scene line through the undistorted point (Eq. 13 in Eq. 7).
    root_weight(i) = weights.empty() ? 1.0 : std::sqrt(weights[i]);
    rows.row(i) = root_weight(i) * undistort_homogeneous(points[i], alpha).transpose();
    if (root_weight(i) > 0.0) ++weighted_points;
  }
  const Eigen::JacobiSVD<Rows> svd(rows, Eigen::ComputeFullV);
  const auto line = solve_constrained(svd, alpha);
  if (!line) return std::nullopt;

  ArcFit fit;
  fit.line = *line;
  fit.residuals.resize(points.size());
  double weighted_squares = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto d = signed_distance_to_distorted_line(*line, alpha, points[i]);
    if (!d) return std::nullopt;  // the best fit is no real circle
    fit.residuals[i] = *d;
    weighted_squares += root_weight(i) * root_weight(i) * *d * *d;
  }
  fit.sigma = weighted_points > 2 ? std::sqrt(weighted_squares / static_cast<double>(weighted_points - 2)) : 0.0;

  // First order: the equations divided by |grad P| = sqrt(l^T E l) have the distances as
  // residuals, with variance sigma^2 / w_i, so cov(l) = sigma^2 |grad P|^2 (A^T A)^+ on
  // the plane orthogonal to l (A^T A without its near-null direction, ~l).
  const double gradient_squared = line->head<2>().squaredNorm() - 4.0 * alpha * line->z() * line->z();
  const Vec3 s = svd.singularValues();
  const Mat3& v = svd.matrixV();
  const Mat3 pseudo_inverse = v.col(0) * v.col(0).transpose() / (s(0) * s(0)) +
                              v.col(1) * v.col(1).transpose() / (s(1) * s(1));
  const Mat3 across = Mat3::Identity() - *line * line->transpose();
  fit.line_covariance = fit.sigma * fit.sigma * gradient_squared * across * pseudo_inverse * across;
  const Eigen::DiagonalMatrix<double, 3> to_center(1.0, 1.0, -2.0 * alpha);  // (n, s) from l
  fit.center = circle_center_of_line(*line, alpha);
  fit.center_covariance = to_center * fit.line_covariance * to_center;
  return fit;
}

}  // namespace divcam::model
