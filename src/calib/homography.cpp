#include "divcam/calib/homography.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <vector>

namespace divcam::calib {
namespace {

constexpr double kMaxFocal = 20.0;  // half sensor diagonals

// Hartley's conditioning: centroid to the origin, mean distance sqrt(2).
Mat3 conditioning(std::span<const Vec2> points) {
  Vec2 mean = Vec2::Zero();
  for (const Vec2& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  double spread = 0.0;
  for (const Vec2& p : points) spread += (p - mean).norm();
  spread /= static_cast<double>(points.size());
  const double s = spread > 0.0 ? std::sqrt(2.0) / spread : 1.0;
  Mat3 t;
  t << s, 0, -s * mean.x(), 0, s, -s * mean.y(), 0, 0, 1;
  return t;
}

// q_i ~ M p_i for homogeneous 3-vectors, from the two independent rows of
// q_i x (M p_i) = 0 each: the unit null vector of the stack, if it is well separated.
std::optional<Mat3> dlt(std::span<const Vec3> p, std::span<const Vec3> q) {
  Eigen::MatrixXd a(2 * p.size(), 9);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto r = static_cast<Eigen::Index>(2 * i);
    a.row(r) << 0, 0, 0, -q[i].z() * p[i].transpose(), q[i].y() * p[i].transpose();
    a.row(r + 1) << q[i].z() * p[i].transpose(), 0, 0, 0, -q[i].x() * p[i].transpose();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  if (sv.size() < 8 || !(sv(7) > 1e-9 * sv(0))) return std::nullopt;  // 4 pairs: 8 rows
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Mat3 m;
  m << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  return m;
}

}  // namespace

std::optional<Mat3> homography_from_points(std::span<const Vec2> from, std::span<const Vec2> to) {
  if (from.size() != to.size() || from.size() < 4) return std::nullopt;
  const Mat3 tf = conditioning(from);
  const Mat3 tt = conditioning(to);
  std::vector<Vec3> p, q;
  for (std::size_t i = 0; i < from.size(); ++i) {
    p.push_back(tf * from[i].homogeneous());
    q.push_back(tt * to[i].homogeneous());
  }
  const auto h = dlt(p, q);
  if (!h) return std::nullopt;
  const Mat3 out = tt.inverse() * *h * tf;
  return Mat3(out / out.norm());
}

std::optional<Mat3> homography_from_lines(std::span<const Vec3> from, std::span<const Vec3> to) {
  // Lines map by H^-T, so from ~ G to with G = H^T.
  if (from.size() != to.size() || from.size() < 4) return std::nullopt;
  std::vector<Vec3> p, q;
  for (std::size_t i = 0; i < from.size(); ++i) {
    p.push_back(to[i].normalized());
    q.push_back(from[i].normalized());
  }
  const auto g = dlt(p, q);
  if (!g) return std::nullopt;
  const Mat3 h = g->transpose();
  return Mat3(h / h.norm());
}

std::optional<double> focal_length_from_homographies(std::span<const Mat3> homographies) {
  // h1^T w h2 = 0 and h1^T w h1 = h2^T w h2 with w = diag(1/c^2, 1/c^2, 1):
  //   w (h11 h12 + h21 h22) + h31 h32 = 0
  //   w (h11^2 + h21^2 - h12^2 - h22^2) + h31^2 - h32^2 = 0
  double aa = 0.0, ab = 0.0, bb = 0.0;
  std::vector<std::pair<double, double>> rows;
  for (const Mat3& raw : homographies) {
    const Mat3 h = raw / raw.norm();
    rows.emplace_back(h(0, 0) * h(0, 1) + h(1, 0) * h(1, 1), h(2, 0) * h(2, 1));
    rows.emplace_back(h(0, 0) * h(0, 0) + h(1, 0) * h(1, 0) - h(0, 1) * h(0, 1) - h(1, 1) * h(1, 1),
                      h(2, 0) * h(2, 0) - h(2, 1) * h(2, 1));
  }
  for (const auto& [a, b] : rows) {
    aa += a * a;
    ab += a * b;
    bb += b * b;
  }
  if (!(aa > 0.0)) return std::nullopt;
  const double w = -ab / aa;
  if (!(w > 0.0)) return std::nullopt;
  // Relative uncertainty of w from the residual spread of the constraints.
  double residual = 0.0;
  for (const auto& [a, b] : rows) residual += (a * w + b) * (a * w + b);
  const double dof = std::max<double>(static_cast<double>(rows.size()) - 1.0, 1.0);
  const double sigma_w = std::sqrt(residual / dof / aa);
  // Tiny b (a board facing the camera) makes w itself tiny against its noise.
  if (rows.size() > 1 && sigma_w > 0.1 * w) return std::nullopt;
  if (std::sqrt(bb) < 1e-9 * std::sqrt(aa)) return std::nullopt;
  // A board facing the camera leaves w at the level of its noise, which the residual of
  // two constraints cannot always tell: c above kMaxFocal (a diagonal field of view
  // below about 6 degrees) is taken for that, not for a lens.
  if (w < 1.0 / (kMaxFocal * kMaxFocal)) return std::nullopt;
  return 1.0 / std::sqrt(w);
}

}  // namespace divcam::calib
