#include "divcam/model/circle_through_point.hpp"

#include <cmath>

namespace divcam::model {
namespace {

// The paper's w: unit length, turned so that <w, x> >= 0.
std::optional<Vec2> oriented_normal(const Vec2& x, const Vec2& normal) {
  const double length = normal.norm();
  if (!normal.allFinite() || !x.allFinite() || !(length > 0.0)) return std::nullopt;
  const Vec2 w = normal / length;
  return w.dot(x) < 0.0 ? Vec2(-w) : w;
}

}  // namespace

Vec3 center_line_through_point(const Vec2& x, double alpha) {
  // Eq. 29 multiplied by 2 alpha s: 2 alpha <x, n> = (1 + alpha x^2) s.
  return {2.0 * alpha * x.x(), 2.0 * alpha * x.y(), -(1.0 + alpha * x.squaredNorm())};
}

std::optional<double> arc_curvature(const Vec2& x, const Vec2& normal, double alpha) {
  const auto w = oriented_normal(x, normal);
  const double denominator = 1.0 - alpha * x.squaredNorm();
  if (!w || !(denominator != 0.0)) return std::nullopt;
  const double kappa = 2.0 * alpha * w->dot(x) / denominator;  // Eq. 31
  if (!std::isfinite(kappa)) return std::nullopt;
  return kappa;
}

std::optional<Vec3> arc_center(const Vec2& x, const Vec2& normal, double alpha) {
  const auto w = oriented_normal(x, normal);
  if (!w) return std::nullopt;
  const double s = 2.0 * alpha * w->dot(x);  // Eq. 32 times 2 alpha <w, x>
  Vec3 center;
  center.head<2>() = s * x + (1.0 - alpha * x.squaredNorm()) * *w;
  center.z() = s;
  return center;
}

std::optional<double> alpha_vote(const Vec2& x, const Vec2& normal, double curvature) {
  const auto w = oriented_normal(x, normal);
  if (!w || !std::isfinite(curvature)) return std::nullopt;
  const double vote = curvature / (curvature * x.squaredNorm() + 2.0 * w->dot(x));  // Eq. 33
  if (!std::isfinite(vote)) return std::nullopt;
  return vote;
}

}  // namespace divcam::model
