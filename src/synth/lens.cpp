#include "divcam/synth/lens.hpp"

#include <cmath>
#include <limits>

#include "divcam/core/error.hpp"
#include "divcam/model/division.hpp"

namespace divcam::synth {
namespace {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;  // clang 14 has no aggregate deduction

// Eq. 3 restricted to where it is one-to-one: inside C_alpha for alpha < 0, and below the
// fold |x|^2 = 1/alpha of |x| / (1 + alpha |x|^2) for alpha > 0 (beyond it Eq. 6 returns
// the other preimage, so those pixels see nothing).
std::optional<Vec2> undistort_division(double alpha, const Vec2& x) {
  if (alpha > 0.0 && alpha * x.squaredNorm() >= 1.0) return std::nullopt;
  return model::DivisionModel(alpha).undistort(x);
}

// Brown: f(r) = r (1 + k1 r^2 + k2 r^4) is one-to-one up to its first stationary point,
// the smallest positive root s = r^2 of f'(r) = 1 + 3 k1 s + 5 k2 s^2.
double brown_fold_squared(const BrownLens& lens) {
  const double a = 5.0 * lens.k2, b = 3.0 * lens.k1;
  double fold = std::numeric_limits<double>::infinity();
  if (a == 0.0) {
    if (b < 0.0) fold = -1.0 / b;
    return fold;
  }
  const double disc = b * b - 4.0 * a;
  if (disc < 0.0) return fold;
  for (double root : {(-b - std::sqrt(disc)) / (2.0 * a), (-b + std::sqrt(disc)) / (2.0 * a)})
    if (root > 0.0) fold = std::min(fold, root);
  return fold;
}

double brown_radius(const BrownLens& lens, double r) {
  const double s = r * r;
  return r * (1.0 + s * (lens.k1 + s * lens.k2));
}

std::optional<Vec2> distort_brown(const BrownLens& lens, const Vec2& xi) {
  const double s = xi.squaredNorm();
  if (!(s < brown_fold_squared(lens))) return std::nullopt;
  return xi * (1.0 + s * (lens.k1 + s * lens.k2));
}

// Inverts f on [0, fold) by Newton steps kept inside a shrinking bracket (f is increasing
// there, so bisection is the safe fallback).
std::optional<Vec2> undistort_brown(const BrownLens& lens, const Vec2& x) {
  const double target = x.norm();
  if (!std::isfinite(target)) return std::nullopt;
  if (target == 0.0) return x;
  const double fold_squared = brown_fold_squared(lens);
  double hi = std::isfinite(fold_squared) ? std::sqrt(fold_squared) : std::max(1.0, 2.0 * target);
  if (std::isfinite(fold_squared)) {
    if (!(brown_radius(lens, hi) > target)) return std::nullopt;
  } else {
    while (brown_radius(lens, hi) < target) hi *= 2.0;
  }
  double lo = 0.0;
  double r = target < hi ? target : 0.5 * hi;  // f(r) ~ r near the center
  for (int i = 0; i < 100; ++i) {
    const double f = brown_radius(lens, r) - target;
    (f > 0.0 ? hi : lo) = r;
    const double s = r * r;
    const double derivative = 1.0 + s * (3.0 * lens.k1 + 5.0 * lens.k2 * s);
    double next = r - f / derivative;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - r) <= 1e-16 * (1.0 + r)) {
      r = next;
      break;
    }
    r = next;
  }
  return x * (r / target);
}

bool finite(double v) { return std::isfinite(v); }

}  // namespace

std::optional<Vec2> undistort(const Lens& lens, const Vec2& x) {
  return std::visit(Overloaded{
                        [&](const DivisionLens& l) { return undistort_division(l.alpha, x); },
                        [&](const BrownLens& l) { return undistort_brown(l, x); },
                        [&](const IteratedLens& l) -> std::optional<Vec2> {
                          // Eq. 34: two division steps in turn.
                          const auto x1 = undistort_division(l.alpha1, x);
                          if (!x1) return std::nullopt;
                          return undistort_division(l.alpha2, *x1);
                        },
                    },
                    lens);
}

std::optional<Vec2> distort(const Lens& lens, const Vec2& xi) {
  return std::visit(Overloaded{
                        [&](const DivisionLens& l) { return model::DivisionModel(l.alpha).distort(xi); },
                        [&](const BrownLens& l) { return distort_brown(l, xi); },
                        [&](const IteratedLens& l) -> std::optional<Vec2> {
                          // Eq. 35: the inverse steps (Eq. 6) in reverse order.
                          const auto x1 = model::DivisionModel(l.alpha2).distort(xi);
                          if (!x1) return std::nullopt;
                          return model::DivisionModel(l.alpha1).distort(*x1);
                        },
                    },
                    lens);
}

void validate(const Lens& lens) {
  const bool ok = std::visit(Overloaded{
                                 [](const DivisionLens& l) { return finite(l.alpha); },
                                 [](const BrownLens& l) { return finite(l.k1) && finite(l.k2); },
                                 [](const IteratedLens& l) { return finite(l.alpha1) && finite(l.alpha2); },
                             },
                             lens);
  if (!ok) throw Error(lens_name(lens) + " lens: parameters must be finite numbers");
}

std::string lens_name(const Lens& lens) {
  return std::visit(Overloaded{
                        [](const DivisionLens&) { return std::string("division"); },
                        [](const BrownLens&) { return std::string("brown"); },
                        [](const IteratedLens&) { return std::string("iterated"); },
                    },
                    lens);
}

}  // namespace divcam::synth
