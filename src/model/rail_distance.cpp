#include "divcam/model/rail_distance.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "divcam/core/error.hpp"
#include "divcam/model/cross_ratio.hpp"
#include "divcam/model/propagation.hpp"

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

// The most likely line's iterations stop below this change of the unit line, or after
// kMaxIterations; the central differences of sigma step kStep of a standard deviation.
constexpr double kConverged = 1e-12;
constexpr int kMaxIterations = 50;
constexpr double kStep = 0.05;

struct OnLine {
  Vec3 line;                   // unit o, the common line (for lines: their common point)
  std::array<Vec3, 4> centers;  // the centers moved onto it
};

// The common line o that fits the four centers best under their covariances S_k (none
// along its center): the minimum of sum_k (m_k . o)^2 / (o^T S_k o), the first-order
// likelihood of centers that lie on one line, by the fundamental numerical scheme
// (Chojnacki, Brooks, van den Hengel, Gawley 2000) from `start`; each center then moves
// along its covariance onto the line, m_k - S_k o (m_k . o) / (o^T S_k o): the most
// likely collinear centers, to first order. std::nullopt where a covariance leaves a
// center's distance to the line unknown (o^T S_k o = 0) or the scheme does not settle.
std::optional<OnLine> collinear_centers(const std::array<Vec3, 4>& m, const std::array<Mat3, 4>& s, Vec3 start) {
  Vec3 o = start.normalized();
  for (int iteration = 0;; ++iteration) {
    Mat3 scheme = Mat3::Zero();
    for (int k = 0; k < 4; ++k) {
      const double spread = o.dot(s[k] * o);
      if (!(spread > 0.0)) return std::nullopt;
      const double residual = m[k].dot(o) / spread;
      scheme += m[k] * m[k].transpose() / spread - residual * residual * s[k];
    }
    Eigen::SelfAdjointEigenSolver<Mat3> solver;
    solver.computeDirect(scheme);
    if (solver.info() != Eigen::Success) return std::nullopt;
    // The eigenvalue nearest zero: at the minimum, scheme o = 0.
    int nearest = 0;
    for (int j = 1; j < 3; ++j)
      if (std::abs(solver.eigenvalues()(j)) < std::abs(solver.eigenvalues()(nearest))) nearest = j;
    Vec3 next = solver.eigenvectors().col(nearest);
    if (next.dot(o) < 0.0) next = -next;
    const double change = (next - o).norm();
    o = next;
    if (change < kConverged) break;
    if (iteration + 1 == kMaxIterations) return std::nullopt;
  }
  OnLine result{o, {}};
  for (int k = 0; k < 4; ++k) result.centers[k] = m[k] - s[k] * o * (m[k].dot(o) / o.dot(s[k] * o));
  return result;
}

// q = (m1, m4; m3, m2) of centers on the line o by Eq. 21, which needs no scaling: each
// center appears once above and once below.
double q_on_line(const OnLine& c) {
  const auto det = [&](int u, int v) { return c.centers[u].cross(c.centers[v]).dot(c.line); };
  return det(0, 2) * det(1, 3) / (det(0, 1) * det(2, 3));
}

// sigma of the orthogonal projection (cross_ratio.hpp), from the gradient of Eq. 21.
RailDistance orthogonal_sigma(RailDistance result, const CrossRatio& ratio, const std::array<Mat3, 4>& covariances,
                              double gauge) {
  // The cross-ratio was taken in the order (m1, m4, m3, m2): gradient[j] belongs to
  // center order[j].
  constexpr std::array<int, 4> order{0, 3, 2, 1};
  double variance_q = 0.0;
  for (int j = 0; j < 4; ++j) {
    const Vec3& g = ratio.gradient[j];
    variance_q += g.dot(covariances[order[j]] * g);
  }
  result.sigma = gauge * std::sqrt(std::max(variance_q, 0.0)) / (2.0 * std::sqrt(result.q));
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

RailDistance rail_distance(const std::array<Vec3, 4>& centers, const std::array<Mat3, 4>& covariances, double gauge,
                           Collinear collinear) {
  check_gauge(gauge);
  for (int k = 0; k < 4; ++k) {
    if (!covariances[k].allFinite()) {
      throw Error("rail distance: the covariance of center " + std::to_string(k + 1) + " is not finite");
    }
  }
  std::optional<CrossRatio> ratio;
  RailDistance result = evaluate(centers, gauge, ratio);
  if (!result.ok()) return result;
  if (collinear == Collinear::orthogonal) return orthogonal_sigma(result, *ratio, covariances, gauge);

  // The covariances without their part along each center: a change of its scale, which
  // q ignores and which would let a center shrink onto the line.
  std::array<Mat3, 4> across;
  for (int k = 0; k < 4; ++k) {
    const Vec3 u = centers[k].normalized();
    const Mat3 off = Mat3::Identity() - u * u.transpose();
    across[k] = off * covariances[k] * off;
  }
  const std::optional<OnLine> line = collinear_centers(centers, across, ratio->line);
  if (line) {
    const std::optional<CrossRatio> likely =
        cross_ratio(line->centers[0], line->centers[3], line->centers[2], line->centers[1]);
    if (likely && likely->value > 0.0) {
      // sigma through the projection, to first order.
      const std::optional<double> variance_q =
          first_order_variance(centers, across, kStep, [&](const std::array<Vec3, 4>& moved) -> std::optional<double> {
            const std::optional<OnLine> at = collinear_centers(moved, across, line->line);
            if (!at) return std::nullopt;
            return q_on_line(*at);
          });
      if (!variance_q) return orthogonal_sigma(result, *ratio, covariances, gauge);
      result.q = likely->value;
      result.distance = std::sqrt(result.q) * gauge;  // Eq. 28
      result.sigma = gauge * std::sqrt(*variance_q) / (2.0 * std::sqrt(result.q));
      return result;
    }
  }
  return orthogonal_sigma(result, *ratio, covariances, gauge);
}

}  // namespace divcam::model
