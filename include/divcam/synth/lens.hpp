// The lenses of the synthetic camera, all in the normalised coordinates of Eq. 1:
// the division model (Eq. 3/6, what divcam assumes), and two for model-mismatch tests:
// Brown's radial polynomial and the iterated two-parameter division model (Eq. 34/35).
//
// undistort: x (sensor) -> xi (scene plane), what the renderer needs to cast rays.
// distort:   xi -> x, what the ground truth uses to project scene points forward.
// Both are restricted to the domain where the lens is one-to-one (a real lens images each
// direction once), and return std::nullopt outside it.
#pragma once

#include <optional>
#include <string>
#include <variant>

#include "divcam/model/types.hpp"

namespace divcam::synth {

using model::Vec2;

// Eq. 3: xi = x / (1 + alpha |x|^2).
struct DivisionLens {
  double alpha = 0.0;
};

// Brown's radial distortion: x = xi (1 + k1 |xi|^2 + k2 |xi|^4).
struct BrownLens {
  double k1 = 0.0;
  double k2 = 0.0;
};

// Eq. 34 with n = 2: x1 = x / (1 + alpha1 |x|^2), xi = x1 / (1 + alpha2 |x1|^2).
struct IteratedLens {
  double alpha1 = 0.0;
  double alpha2 = 0.0;
};

using Lens = std::variant<DivisionLens, BrownLens, IteratedLens>;

std::optional<Vec2> undistort(const Lens& lens, const Vec2& x);
std::optional<Vec2> distort(const Lens& lens, const Vec2& xi);

// Throws divcam::Error for non-finite parameters.
void validate(const Lens& lens);

// "division", "brown", "iterated".
std::string lens_name(const Lens& lens);

}  // namespace divcam::synth
