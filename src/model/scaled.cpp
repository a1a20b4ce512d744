#include "divcam/model/scaled.hpp"

#include <cmath>
#include <string>

#include "divcam/core/error.hpp"
#include "divcam/model/division.hpp"

namespace divcam::model {

double focal_rescaled_alpha(double alpha, double focal_length) {
  if (!std::isfinite(alpha) || !std::isfinite(focal_length) || !(focal_length > 0.0)) {
    throw Error("focal rescaling (Eq. 5) needs a finite alpha and a focal length c > 0, got alpha " +
                std::to_string(alpha) + ", c " + std::to_string(focal_length));
  }
  return alpha * focal_length * focal_length;  // Eq. 5
}

ScaledForm scaled_form(double alpha) {
  if (!(alpha != 0.0) || !std::isfinite(alpha)) {
    throw Error("scaled form (Eq. 11-12) needs a finite alpha != 0, got " + std::to_string(alpha));
  }
  return alpha > 0.0 ? ScaledForm::pincushion : ScaledForm::barrel;
}

Vec2 to_scaled(const Vec2& x, double alpha) {
  return std::sqrt(std::abs(alpha)) * x;  // Eq. 11
}

Vec2 from_scaled(const Vec2& x_bar, double alpha) {
  scaled_form(alpha);  // validates alpha != 0
  return x_bar / std::sqrt(std::abs(alpha));  // Eq. 11
}

// Eq. 12 is Eq. 3 / Eq. 6 with alpha = +-1, so it reuses the model and its domains.
std::optional<Vec2> undistort_scaled(const Vec2& x_bar, ScaledForm form) {
  return DivisionModel(static_cast<double>(form)).undistort(x_bar);
}

std::optional<Vec2> distort_scaled(const Vec2& xi_bar, ScaledForm form) {
  return DivisionModel(static_cast<double>(form)).distort(xi_bar);
}

}  // namespace divcam::model
