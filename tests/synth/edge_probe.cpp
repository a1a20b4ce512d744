#include "edge_probe.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>

namespace divcam::synth::testing {
namespace {

struct EdgeFit {
  Vec2 origin, along, across;
  Eigen::Vector3d coeff;  // across-offset = c0 + c1 t + c2 t^2
  Vec2 at(double t) const { return origin + t * along + (coeff[0] + t * (coeff[1] + t * coeff[2])) * across; }
};

std::optional<EdgeFit> fit_edge(const std::vector<Vec2>& points, const Vec2& origin, const Vec2& direction) {
  if (points.size() < 6) return std::nullopt;
  EdgeFit fit{origin, direction, Vec2(-direction.y(), direction.x()), {}};
  Eigen::MatrixXd A(points.size(), 3);
  Eigen::VectorXd y(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec2 d = points[i] - origin;
    const double t = d.dot(fit.along);
    A.row(static_cast<Eigen::Index>(i)) << 1.0, t, t * t;
    y[static_cast<Eigen::Index>(i)] = d.dot(fit.across);
  }
  fit.coeff = A.colPivHouseholderQr().solve(y);
  return fit;
}

}  // namespace

std::optional<Vec2> edge_crossing(const cv::Mat& grey, const Vec2& near, bool along_row, int half_window,
                                  double black, double white) {
  const int u0 = static_cast<int>(std::lround(near.x()));
  const int v0 = static_cast<int>(std::lround(near.y()));
  const int center = along_row ? u0 : v0;
  const int lo = center - half_window, hi = center + half_window;
  const int limit = along_row ? grey.cols : grey.rows;
  if (lo < 0 || hi >= limit || (along_row ? v0 < 0 || v0 >= grey.rows : u0 < 0 || u0 >= grey.cols))
    return std::nullopt;
  auto coverage = [&](int k) {
    const double value = along_row ? grey.at<std::uint8_t>(v0, k) : grey.at<std::uint8_t>(k, u0);
    return (value - black) / (white - black);  // white share of the pixel
  };
  const double first = coverage(lo), last = coverage(hi);
  // Both window ends must be pure: one dark, one light.
  if (!(std::abs(std::min(first, last)) < 0.02 && std::abs(std::max(first, last) - 1.0) < 0.02)) return std::nullopt;
  double white_sum = 0.0;
  for (int k = lo; k <= hi; ++k) white_sum += coverage(k);
  const double edge = first < last ? hi + 0.5 - white_sum : lo - 0.5 + white_sum;
  return along_row ? Vec2(edge, v0) : Vec2(u0, edge);
}

std::vector<Vec2> edge_points(const cv::Mat& grey, const Vec2& from, const Vec2& to, double start, double stop,
                              int half_window, double black, double white) {
  const Vec2 direction = (to - from).normalized();
  // A steep edge is scanned along pixel rows, one point per row (a flat one per column).
  const bool along_row = std::abs(direction.y()) > std::abs(direction.x());
  const double step = 1.0 / std::max(std::abs(direction.x()), std::abs(direction.y()));  // one row/column
  std::vector<Vec2> points;
  int last = std::numeric_limits<int>::min();
  for (double s = start; s <= stop; s += 0.25 * step) {
    const Vec2 at = from + s * direction;
    const int line = static_cast<int>(std::lround(along_row ? at.y() : at.x()));
    if (line == last) continue;
    last = line;
    const auto p = edge_crossing(grey, at, along_row, half_window, black, white);
    if (p) points.push_back(*p);
  }
  return points;
}

std::optional<Vec2> locate_corner(const cv::Mat& grey, const Vec2& seed, const Vec2& a, const Vec2& b,
                                  double black, double white) {
  constexpr int kHalfWindow = 3;
  const double start = kHalfWindow + 3.0;
  auto edge = [&](const Vec2& towards) {
    const double stop = std::min(0.45 * (towards - seed).norm(), 40.0);
    return fit_edge(edge_points(grey, seed, towards, start, stop, kHalfWindow, black, white), seed,
                    (towards - seed).normalized());
  };
  const auto ea = edge(a), eb = edge(b);
  if (!ea || !eb) return std::nullopt;
  // Solve ea.at(s) = eb.at(t) by Newton steps from the seed (the edges cross at a large angle).
  double s = 0.0, t = 0.0;
  for (int i = 0; i < 20; ++i) {
    const Vec2 r = ea->at(s) - eb->at(t);
    const double h = 1e-4;
    Eigen::Matrix2d J;
    J.col(0) = (ea->at(s + h) - ea->at(s - h)) / (2 * h);
    J.col(1) = -(eb->at(t + h) - eb->at(t - h)) / (2 * h);
    const Eigen::Vector2d step = J.colPivHouseholderQr().solve(r);
    s -= step[0];
    t -= step[1];
    if (step.norm() < 1e-10) break;
  }
  return ea->at(s);
}

}  // namespace divcam::synth::testing
