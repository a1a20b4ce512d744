// Rescalings of the division model (paper, Sec. 3.2 and 4.3).
//
// Eq. 5: with the scene and sensor planes rescaled so that the adjusted focal length is
// c = 1, the distortion parameter becomes alpha_hat = alpha c^2.
// Eq. 11-12: with x_bar = sqrt|alpha| x and xi_bar = sqrt|alpha| xi every model is one
// of the two normal forms alpha = +1 or alpha = -1.
#pragma once

#include <optional>

#include "divcam/model/types.hpp"

namespace divcam::model {

// Eq. 5: alpha_hat = alpha c^2. Throws divcam::Error unless c > 0 and both are finite.
double focal_rescaled_alpha(double alpha, double focal_length);

// Eq. 11: x_bar = sqrt|alpha| x (the same factor maps xi to xi_bar).
Vec2 to_scaled(const Vec2& x, double alpha);
// Eq. 11 solved for x. Throws divcam::Error for alpha == 0, where the scaling collapses.
Vec2 from_scaled(const Vec2& x_bar, double alpha);

// The sign of alpha selecting the normal form of Eq. 12.
enum class ScaledForm { pincushion = +1, barrel = -1 };  // alpha > 0, alpha < 0
ScaledForm scaled_form(double alpha);  // throws divcam::Error for alpha == 0

// Eq. 12, left: xi_bar = x_bar / (1 +- x_bar^2); std::nullopt on C_alpha (x_bar^2 = 1,
// barrel form).
std::optional<Vec2> undistort_scaled(const Vec2& x_bar, ScaledForm form);
// Eq. 12, right: x_bar = xi_bar / (1/2 + sqrt(1/4 -+ xi_bar^2)); std::nullopt outside the
// domain xi_bar^2 <= 1/4 of the pincushion form.
std::optional<Vec2> distort_scaled(const Vec2& xi_bar, ScaledForm form);

}  // namespace divcam::model
