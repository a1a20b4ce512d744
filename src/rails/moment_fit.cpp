#include "moment_fit.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "divcam/model/circle.hpp"
#include "divcam/model/homogeneous.hpp"

namespace divcam::rails {
namespace {

// As in model::fit_arc, on squared singular values: below these ratios the points leave
// the line undetermined (rank < 2), or fit one line exactly (rank 2, nothing to weigh;
// the eigen-decomposition of A^T A resolves S^2 only down to ~1e-16 S_max^2).
constexpr double kRankTolerance = 1e-12;
constexpr double kExactFitTolerance = 1e-13;

}  // namespace

std::optional<MomentFit> fit_arc_moments(std::span<const model::Vec2> x, double alpha) {
  if (x.size() < 3) return std::nullopt;
  model::Mat3 moments = model::Mat3::Zero();
  model::Vec3 row_sum = model::Vec3::Zero();
  for (const model::Vec2& p : x) {
    // Eq. 29 as the scene line through the undistorted point (Eq. 13 in Eq. 7).
    const model::Vec3 e = model::undistort_homogeneous(p, alpha);
    moments.selfadjointView<Eigen::Lower>().rankUpdate(e);
    row_sum += e;
  }
  moments = moments.selfadjointView<Eigen::Lower>();
  const Eigen::SelfAdjointEigenSolver<model::Mat3> decomposition(moments);
  if (decomposition.info() != Eigen::Success) return std::nullopt;
  // Ascending eigenvalues: S^2 in reverse order of the SVD.
  const model::Vec3 s2 = decomposition.eigenvalues().cwiseMax(0.0);
  const model::Mat3& v = decomposition.eigenvectors();
  if (!(s2(1) > kRankTolerance * s2(2))) return std::nullopt;

  // min |A l|^2 / (l^T E l), E = diag(1, 1, -4 alpha) (model/arc_fit.hpp): with
  // Y = V S V^T and l = Y^-1 u, the top eigenvector of Y^-1 E Y^-1.
  model::Vec3 line;
  if (!(s2(0) > kExactFitTolerance * s2(2))) {
    line = v.col(0);
  } else {
    const model::Mat3 y_inverse = v * s2.cwiseSqrt().cwiseInverse().asDiagonal() * v.transpose();
    const Eigen::DiagonalMatrix<double, 3> e(1.0, 1.0, -4.0 * alpha);
    const Eigen::SelfAdjointEigenSolver<model::Mat3> constrained(y_inverse * e * y_inverse);
    if (!(constrained.eigenvalues()(2) > 0.0)) return std::nullopt;  // no real circle fits
    line = (y_inverse * constrained.eigenvectors().col(2)).normalized();
  }

  double squares = 0.0;
  for (const model::Vec2& p : x) {
    const auto d = model::signed_distance_to_distorted_line(line, alpha, p);
    if (!d) return std::nullopt;  // the best fit is no real circle
    squares += *d * *d;
  }
  const double n = static_cast<double>(x.size());
  MomentFit fit;
  fit.rms = std::sqrt(squares / n);
  fit.sigma = std::sqrt(squares / (n - 2.0));
  // cov(l) = sigma^2 |grad P|^2 (A^T A)^+ on the plane orthogonal to l (model/arc_fit.hpp).
  const double gradient_squared = line.head<2>().squaredNorm() - 4.0 * alpha * line.z() * line.z();
  const model::Mat3 pseudo_inverse =
      v.col(2) * v.col(2).transpose() / s2(2) + v.col(1) * v.col(1).transpose() / s2(1);
  const model::Mat3 across = model::Mat3::Identity() - line * line.transpose();
  model::Mat3 covariance = fit.sigma * fit.sigma * gradient_squared * across * pseudo_inverse * across;
  // Gauss-Newton on the residuals A_i l / |grad P|: a common shift s of all of them moves
  // l by |grad P| (A^T A)^+ sum_i A_i s.
  const model::Vec3 shift = std::sqrt(gradient_squared) * across * pseudo_inverse * row_sum;

  // Scaled to |(a, b)| = 1, the convention of a rail's line.
  const double scale = line.head<2>().norm();
  if (!(scale > 0.0)) return std::nullopt;  // the line at infinity: no rail
  fit.line = line / scale;
  fit.line_covariance = covariance / (scale * scale);
  fit.shift_gradient = shift / scale;
  const Eigen::DiagonalMatrix<double, 3> to_center(1.0, 1.0, -2.0 * alpha);  // (n, s) from l
  fit.center = model::circle_center_of_line(fit.line, alpha);
  fit.center_covariance = to_center * fit.line_covariance * to_center;
  return fit;
}

}  // namespace divcam::rails
