// The types the rail meter's users set and read: the options of each stage (RailMeterOptions,
// rail_meter.hpp, holds one of each) and a rail found in a frame (Measurement::rails). The
// stages themselves are the meter's own (src/rails/).
#pragma once

#include <array>
#include <optional>
#include <string_view>
#include <vector>

#include "divcam/model/types.hpp"

namespace divcam::rails {

// Which strips are rail heads: polished heads are brighter than the ballast, rusty heads
// of a little-used track often darker; `either` finds both kinds (each point says which).
enum class Polarity { bright, dark, either };
// The polarities' names, in the enum's order: what options and config files say.
inline constexpr std::array<std::string_view, 3> kPolarityNames{"bright", "dark", "either"};
std::string_view name(Polarity polarity);
// One of kPolarityNames; std::nullopt for anything else.
std::optional<Polarity> parse_polarity(std::string_view text);

// A rail found in a frame: the constrained arc fit (Eq. 29) to the ridge points of its head.
struct Rail {
  // The undistorted scene-plane line l = (a, b, c), |(a, b)| = 1, and the homogeneous
  // center (n, s) = (a, b, -2 alpha c) of its circle (Eq. 9), both with 3x3 covariances
  // in normalised sensor units (Eq. 1).
  model::Vec3 line;
  model::Mat3 line_covariance;
  model::Vec3 center;
  model::Mat3 center_covariance;
  std::vector<model::Vec2> points_px;  // the ridge points the fit used
  std::vector<float> widths_px;        // the head's width at each of points_px
  double rms_px = 0.0;                 // their distance to the fitted arc
  double extent_px = 0.0;              // length of the arc they cover
  double width_px = 0.0;               // median width of the rail head
  Polarity polarity = Polarity::bright;  // of the ridge points it was fitted to
  // Neighbouring ridge points share pixels, the blur and the texture, so their residuals
  // are correlated along the rail. The covariances above are those of this many
  // independent points (n / (1 + 2 sum rho_k), see RailFitter::refine), not of all n.
  double effective_points = 0.0;
};

// The options of each stage, in the order the meter runs them: the ridge detector (rail
// heads), the Hough transform over circle centers, the arc fit, the track selection and
// the sleeper check.
struct RidgeOptions {
  double blur_sigma_px = 1.0;     // Gaussian pre-smoothing
  // Grey levels per pixel after smoothing, for a well-lit ground; the rail meter scales it
  // down in a frame whose ground spans fewer grey levels (docs/architecture.md, lines).
  float min_gradient = 6.0f;
  double max_width_px = 40.0;     // widest rail head the detector pairs edges across
  double min_opposition = 0.85;   // -cos of the angle between the two edge gradients
  Polarity polarity = Polarity::either;
};

struct HoughOptions {
  int theta_bins = 360;             // over 180 degrees
  double rho_bin_px = 2.0;          // bin width in distorted pixels near the center
  double theta_window_deg = 3.0;    // half-width of the direction window of one vote
  int max_peaks = 24;
  double min_votes = 40.0;
};

struct RailFitOptions {
  double gate_px = 4.0;          // first gathering band around a candidate arc
  double final_gate_px = 2.0;    // the band the gate shrinks to over the iterations
  double max_angle_deg = 15.0;   // ridge normal vs arc normal
  int min_points = 30;
  double min_extent_px = 60.0;
  // Rails are continuous: a ridge point on at least every few pixels of the arc (edgels
  // come about one per pixel of an edge; rain, wear and occlusion thin them). Chance
  // alignments in noise spread a few dozen points over hundreds of pixels.
  double min_points_per_px = 0.15;
  int iterations = 4;
  // How far (pixels) a rail's ridge centers may sit off the head's center line as a
  // whole: under the blur a nearby edge (the head's shaded side, a groove) pulls the
  // gradient maxima. One offset per rail, not averaged down by its points, added to the
  // line's covariance.
  double center_bias_px = 0.05;
};

struct SelectionOptions {
  double gauge_m = 1.5;
  // Plausible track distances, in the unit of the gauge. Two vehicles of at least 2.2 m
  // width must pass with some clearance, so no two tracks are closer than about 2.6 m
  // (tram tracks 2.8 m and more, main lines 3.5 m and more); this also rejects a kerb or
  // the inner strip of a grooved rail passing for the rail of a narrow "track".
  double min_distance_m = 2.6;
  double max_distance_m = 12.0;
  double max_concurrency_deg = 2.5;  // a rail's angle off the common vanishing point
  // Rails lie on the ground, below the horizon: their points lie below (larger image rows
  // than) the vanishing point whenever that point is within a few image sizes. Rejects
  // overhead wires, which are concurrent with the rails too. Off for a camera mounted
  // upside down.
  bool ground_below_vanishing_point = true;
  // The camera's largest roll: four rails must have equal gauges on a transversal at
  // most this far from the image horizontal (TrackSelection::gauge_tilt_deg). 90 turns
  // the check off.
  double max_roll_deg = 5.0;
  // Rails converge within a few sensor radii of the image (normalised units, Eq. 1) for a
  // camera looking along them or down at them; sleepers, kerb stones and the rungs of a
  // fence are parallel in the image or meet far to the side.
  double max_vanishing_distance = 4.0;
  // One camera has one roll: the pairs of a frame must imply rolls this close together
  // (the two beside the camera's track; an outer pair ends the row of tracks otherwise).
  double max_roll_spread_deg = 1.5;
};

struct SleeperOptions {
  // The strip's brightness must correlate with itself one sleeper period on by at least
  // this much (normalised autocorrelation of the profile, its slow trend removed). Ballast
  // texture and a smooth wall stay below 0.05 at every lag of the search range on cab
  // video; sleepers of a neighbour track seen obliquely reach 0.2-0.7.
  double min_correlation = 0.15;
  // The strip is sampled where the track is at least this wide: farther out the sleepers
  // (a tenth of the track's width apart at a focal length of 1) blur into one another.
  double min_width_px = 20.0;
};

// Which of the tracks in view a measurement reports (RailMeterOptions::pair).
enum class PairChoice { nearest, left, right };
// The choices' names, in the enum's order: what options and config files say.
inline constexpr std::array<std::string_view, 3> kPairChoiceNames{"nearest", "left", "right"};
std::string_view name(PairChoice choice);
// One of kPairChoiceNames; std::nullopt for anything else.
std::optional<PairChoice> parse_pair_choice(std::string_view text);

}  // namespace divcam::rails
