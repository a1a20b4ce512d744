// Sleepers: what tells a track from two lines a gauge apart that are not one (a rail and
// the foot of a wall, a kerb and a platform edge). A track's sleepers cross between its
// rails at one spacing along it, so the brightness of the strip between the rails repeats
// along the track; a wall's face, a platform's side or the ballast beside a kerb does not.
//
// On the ground plane a row at distance s below the horizon (rows turned by the roll)
// images the ground at a depth proportional to 1/s, whatever the camera's focal length,
// height and pitch. The strip is therefore sampled at equal steps of u = 1/s: the sleepers
// become a signal of one period in u, and the same period on every track of the frame
// (same ground, same spacing, same camera).
#pragma once

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "divcam/model/normalization.hpp"
#include "divcam/model/types.hpp"
#include "divcam/rails/types.hpp"

namespace divcam::rails {

// The profile of the strip between two rails and its autocorrelation.
class SleeperProbe {
 public:
  SleeperProbe(const model::Normalization& normalization, double alpha, const SleeperOptions& options = {});

  // Samples the strip between the two rails (undistorted scene-plane lines through
  // `vanishing`, Eq. 3) on the 8-bit grey distorted frame, from the frame's edge up to
  // where the track is narrower than min_width_px, and correlates it. False when the
  // vanishing point is far off (the rows' depth says nothing then) or the strip is too short
  // to hold three of the longest periods looked for.
  bool measure(const cv::Mat& grey, const model::Vec3& left, const model::Vec3& right, const model::Vec3& vanishing,
               double roll_deg);

  // Of the last strip measured: the period (in u) of its strongest repeat, the highest local
  // peak of the autocorrelation over periods of 0.15 to 1.1 track widths (a sleeper spacing
  // of 0.4-0.5 gauge at a focal length of 0.4-3 in the units of Eq. 1); std::nullopt
  // without a peak.
  std::optional<double> period_u() const;
  // period_u() where its autocorrelation reaches SleeperOptions::min_correlation: a repeat
  // that counts as sleepers (or, on a strip that is no track, as another repeating thing).
  std::optional<double> repeat_u() const;
  // Its autocorrelation at a period (in u), the best within a step of it; 0 outside the range.
  double correlation_at(double period_u) const;

  const SleeperOptions& options() const { return options_; }

 private:
  model::Normalization normalization_;
  double alpha_;
  SleeperOptions options_;
  double step_u_ = 0.0;              // of the last strip: a fortieth of its width (lateral units)
  std::vector<double> profile_;      // brightness per step, then its detrended copy
  std::vector<double> trend_;
  std::vector<double> correlation_;  // by lag, 0..max lag
};

}  // namespace divcam::rails
