// The scene plane's directions for a camera rolled by roll_deg (degrees, the tilt of the
// horizon from the image rows, as TrackSelection::gauge_tilt_deg): along the horizon, and
// down the image away from it, where the ground comes nearer.
#pragma once

#include <cmath>
#include <numbers>

#include "divcam/model/types.hpp"

namespace divcam::rails {

struct Horizon {
  model::Vec2 level, down;
};

inline Horizon horizon(double roll_deg) {
  const double turn = roll_deg * std::numbers::pi / 180.0;
  const model::Vec2 level(std::cos(turn), std::sin(turn));
  return {level, model::Vec2(-level.y(), level.x())};
}

}  // namespace divcam::rails
