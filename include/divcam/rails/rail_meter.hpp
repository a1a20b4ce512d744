// RailMeter: the distance between two parallel tracks, measured per frame on the
// *distorted* image (paper, Sec. 4.9-4.11), without undistorting it and without a focal
// length.
//
//   ridges (rail heads) -> Hough over homogeneous circle centers (Eq. 32) -> constrained
//   arc fits (Eq. 29) -> their vanishing point -> the ground's lines again, and those
//   through it (src/rails/vanishing_search.hpp) -> every track in view (find_tracks) -> the camera's
//   track and its neighbour -> d = sqrt(q) g (Eq. 28)
//
// In a stream, the rails found in one frame seed the next: only bands around the previous
// arcs are searched, and a frame whose tracked rails are lost or fail a check runs the full
// search too (the bands are tried again for up to track_gap_frames such frames). A median
// over the last frames filters the distance. Once the rails are tracked, measuring into a
// reused Measurement allocates nothing (a live source's frames come for as long as it runs).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "divcam/model/normalization.hpp"
#include "divcam/model/types.hpp"
#include "divcam/rails/types.hpp"

namespace divcam::rails {

// Why a measurement is not trustworthy (bit flags; 0 for a good measurement).
enum MeasurementFlag : std::uint32_t {
  kFewerThanFourRails = 1u << 0,  // not four rails of two tracks found
  kNotConcurrent = 1u << 1,       // the rails miss a common vanishing point
  kNonPositiveQ = 1u << 2,        // q <= 0 or degenerate: no real distance
  kSigmaTooLarge = 1u << 3,       // sigma above RailMeterOptions::max_sigma_m
  kOutOfRange = 1u << 4,          // distance outside [min_distance_m, max_distance_m]
  kUnequalGauges = 1u << 5,       // the gauges are equal only on a transversal off the camera's roll
  kNoSleepers = 1u << 6,          // the neighbour shows no sleepers at the camera track's period
  // With no four rails found: the lower half of the frame spans too few grey levels for a
  // rail head to stand out against the ballast (night, underexposure, fog, a covered lens).
  kLowContrast = 1u << 7,
  // A neighbour's rail images much wider than the camera's rails at the same rows: the edge
  // of a platform, a wall or a kerb rather than a rail head (max_neighbour_width_ratio).
  kWideRidge = 1u << 8,
  // With no four rails found: rails' heads go on beyond the far ends of their straight near
  // parts, bending away from them (a curve or points ahead, src/rails/bends.hpp). Eq. 28
  // needs straight parallel rails; those near the camera were not four of two tracks.
  kCurved = 1u << 9,
  // sigma above max_sigma_m, most of it from the tracks' spacing changing across the view
  // (converging or diverging tracks: points, a crossover; src/rails/spacing_change.hpp).
  // Eq. 28 needs parallel tracks.
  kNotParallel = 1u << 10,
};

// The names of the set flags, e.g. {"fewer_than_four_rails"}.
std::vector<std::string> flag_names(std::uint32_t flags);
// Those names joined by ", " for a caption or a log line, empty when no flag is set.
std::string flag_text(std::uint32_t flags);

struct RailHint {
  // Pixel positions (u, v) that one rail passes near, in the distorted frame.
  std::vector<cv::Point2d> points;
};

struct RailMeterOptions {
  RidgeOptions ridges;
  HoughOptions hough;
  RailFitOptions fit;
  // The gauge (between the detected features: rail-head center lines), the plausible
  // distances and the checks that make lines tracks.
  SelectionOptions selection;
  // A neighbour must show the sleepers the camera's own track shows (src/rails/sleepers.hpp);
  // in a frame where the camera's track shows none, it must not repeat at another spacing
  // than sleeper_period_u (below) or twice it, and nothing is asked of it without a period
  // (paved tram track, slab track, snow).
  SleeperOptions sleepers;
  // A neighbour's rails must image at most this many times as wide as the camera's rails at
  // the same rows (src/rails/head_widths.hpp): the same heads at the same depth, the side
  // of a head that catches the light making one up to about twice as wide. The blur widens
  // thin heads alike (to about 3 px at 640x360), so only a strip several pixels wider than
  // a head shows: a platform's or wall's edge, not a slightly wider rail.
  double max_neighbour_width_ratio = 3.0;
  double max_sigma_m = 0.1;  // a distance less certain than this is flagged, not reported
  // Which neighbour of the camera's track is measured when several are in view.
  PairChoice pair = PairChoice::nearest;
  // The camera's roll (the tilt of the transversal on which the gauges are equal,
  // TrackSelection::gauge_tilt_deg), when known (estimate_roll_deg). Without it, in a
  // stream, the median over the frames measured is taken once there are
  // roll_prior_frames of them. Every measurement must agree with it within the tolerance.
  std::optional<double> roll_deg;
  std::size_t roll_prior_frames = 25;
  double roll_tolerance_deg = 0.75;
  // With roll_deg, the width of the camera's track (Track::width), when known
  // (learn_layout): every track must have it within the relative tolerance, and the two
  // tracks of a pair must have one width within the ratio tolerance (same_widths in
  // src/rails/track_selection.hpp): 6 % is a neighbour about 17 cm lower or higher than the
  // camera's track under a camera 3 m above the rails, or a sway of the cab of about one
  // degree off the roll for tracks 4.5 m apart. The learnt width is held for a whole
  // stream, and one track's width spreads from frame to frame (the camera's own track on
  // the Norway cab video: 0.485-0.541, 5th to 95th percentile of the measured frames, about
  // the learnt 0.506), hence the wider tolerance on each.
  std::optional<double> track_width;
  double track_width_tolerance = 0.15;
  double track_width_ratio_tolerance = 0.06;
  // The sleeper period of the camera's track in u (src/rails/sleepers.hpp), when known
  // (learn_layout). Without it, in a stream, the median of the last roll_prior_frames
  // measured frames' periods is taken once three frames showed one. It stands in for a
  // frame whose own track shows no sleepers: a neighbour must then not repeat at another
  // spacing (a platform wall's panels, a fence).
  std::optional<double> sleeper_period_u;
  // Hints: search only inside these regions (pixels), and/or take the four rails that
  // pass nearest these positions (exactly four hints, in any order).
  std::vector<cv::Rect> regions;
  std::vector<RailHint> rails;
  double hint_tolerance_px = 15.0;
  // Streams.
  bool track = true;
  // Half-width of the band searched around a tracked arc. A rail that moves out of it
  // loses its support and is found again by a full search; a wider band lets a
  // neighbouring rail into the first gate of the fit (15 px does at 640x360).
  double track_band_px = 10.0;
  std::size_t filter_window = 9;
  // A tracked pair showed the sleepers when the full search found it; motion blur and
  // compression wipe their texture from a frame now and then, and the rails are the same
  // rails: up to this many tracked frames in a row may lack them (kNoSleepers) before the
  // flag holds again.
  std::size_t sleeper_gap_frames = 2;
  // A frame without a distance (a shadow, a flash, a passing train, a check that failed)
  // does not end the tracking: the next frames still look for the rails about the arcs of
  // the last frame with a distance, for up to this many measured frames in a row (a second
  // at 24 fps when every frame is measured), and run the full search as well when that fails.
  std::size_t track_gap_frames = 24;
};

// An option out of range: its field's name (divcamd's [rails] key) and why.
struct OptionProblem {
  std::string option;
  std::string message;
};
// The first option out of range; std::nullopt when all are in range. The one check of the
// options: RailMeter's constructor throws what it finds, divcamd's config reports it at
// the key.
std::optional<OptionProblem> check_options(const RailMeterOptions& options);

// One pair of neighbouring tracks.
struct PairMeasurement {
  int left_track = 0, right_track = 0;  // indices into the tracks found, left to right
  bool ok = false;
  std::uint32_t flags = kFewerThanFourRails;
  double distance_m = 0.0, sigma_m = 0.0, q = 0.0, concurrency_deg = 0.0;
  std::optional<double> gauge_tilt_deg;
  // How much the spacing changes from the near to the far end of the stretch where all
  // four rails are seen (metres, + where the tracks diverge ahead); sigma_m includes its
  // spread. Both std::nullopt where it is not defined (spacing_change.hpp); the sigma is the
  // change's own, from the lines' covariances.
  std::optional<double> spacing_change_m, spacing_change_sigma_m;
  // The two tracks' widths (lateral units) at the roll prior, left then right; std::nullopt
  // before a roll is known or when the four lines do not meet.
  std::optional<std::array<double, 2>> track_widths;
};

// A rail that bends away beyond its straight part (kCurved): its head followed on from the
// far end of the fitted arc, pixels.
struct Bend {
  Rail rail;
  cv::Point2d from_px, to_px;
};

struct Measurement {
  bool ok = false;
  std::uint32_t flags = kFewerThanFourRails;
  double distance_m = 0.0;  // d of Eq. 28 (meaningful when ok)
  double sigma_m = 0.0;
  double q = 0.0;
  double concurrency_deg = 0.0;
  std::optional<double> gauge_tilt_deg;       // TrackSelection::gauge_tilt_deg
  std::optional<double> spacing_change_m, spacing_change_sigma_m;  // PairMeasurement's
  std::optional<double> filtered_distance_m;  // median of recent ok distances
  std::vector<Rail> rails;                    // up to four, in order across the tracks
  bool tracked = false;                       // found by tracking rather than a full search
  // The camera's track curves ahead: `rails` are the fits to their straight near parts,
  // and the distance theirs.
  bool curve_ahead = false;
  // Every pair of neighbouring tracks found (the full search finds all in view, tracking
  // follows the measured pair), the one `rails` and the fields above report, and the
  // camera's own track; the rails of the tracks outside that pair, two per track, left
  // to right.
  std::vector<PairMeasurement> pairs;
  int measured_pair = -1;
  int reference_track = -1;
  std::vector<Rail> other_rails;
  std::vector<Bend> bends;  // with kCurved, the bends found; empty otherwise
};

class RailMeter {
 public:
  // `normalization` fixes the frame size and the distortion center (Eq. 1). Throws
  // divcam::Error for a size below 8x8, an alpha that puts the image corners on C_alpha,
  // or options out of range.
  RailMeter(const model::Normalization& normalization, double alpha, const RailMeterOptions& options = {});

  // One frame: 8-bit grey, distorted, of the size given at construction. `out`'s vectors
  // are reused: on a tracked frame no heap memory is allocated.
  void measure(const cv::Mat& grey_distorted_frame, Measurement& out);
  Measurement measure(const cv::Mat& grey_distorted_frame);

  // Every distinct straight scene line on the ground that the full search finds in a frame
  // (rails, sleeper edges, kerbs): the candidates the tracks are picked from.
  std::vector<Rail> lines(const cv::Mat& grey_distorted_frame);
  // Every distinct straight scene line in the frame (on the ground or not: poles, walls),
  // the first step of the full search.
  std::vector<Rail> straight_lines(const cv::Mat& grey_distorted_frame);

  // Forgets the tracked rails and the filter (e.g. after a cut in the stream).
  void reset();

  const model::Normalization& normalization() const;
  double alpha() const;
  const RailMeterOptions& options() const;

  RailMeter(RailMeter&&) noexcept;
  RailMeter& operator=(RailMeter&&) noexcept;
  ~RailMeter();

 private:
  struct Impl;  // the stages, their work buffers and what tracking carries between frames
  std::unique_ptr<Impl> impl_;
};

// What a fixed camera keeps from frame to frame, from frames of one stream (a meter with
// `options` but without tracking or priors searching each): the roll, as the mode of the
// rolls that the pairs of tracks with equal gauges beside the camera's track imply (every
// such pair of every frame, TrackLayout::reference_rolls: the true ones pile up, the chance
// ones spread), the median of the densest window of twice roll_tolerance_deg; then, with
// that roll, the width of the camera's track the same way (TrackLayout::reference_widths,
// windows of twice track_width_tolerance). Each std::nullopt when fewer than three frames
// show two tracks.
// The camera track's sleeper period is the median of those of its frames' own tracks that
// show sleepers (at least three).
struct LearntLayout {
  std::optional<double> roll_deg;
  std::optional<double> track_width;
  std::optional<double> sleeper_period_u;
};
LearntLayout learn_layout(std::span<const cv::Mat> grey_distorted_frames, const model::Normalization& normalization,
                          double alpha, RailMeterOptions options);

// The range [low, high] of direction . xi over a rail's points xi on the scene plane (Eq. 3).
std::pair<double, double> scene_range(const Rail& rail, const model::Vec2& direction,
                                      const model::Normalization& normalization, double alpha);
// The stretch [low, high] of a rail's scene-plane line that its points cover, as the
// parameter t of foot + t along (foot the line's point nearest the origin, along its
// direction (-b, a)): scene_range along that direction.
std::pair<double, double> arc_range(const Rail& rail, const model::Normalization& normalization, double alpha);

// Samples the distorted image of the scene line `line` over [low, high] (arc_range),
// extended by `extend` (a fraction of that stretch) at each end, in pixels, into `out`.
void arc_polyline(const model::Vec3& line, double low, double high, const model::Normalization& normalization,
                  double alpha, double extend, int samples, std::vector<cv::Point>& out);
// The same over the stretch the rail's points cover.
std::vector<cv::Point> arc_polyline(const Rail& rail, const model::Normalization& normalization, double alpha,
                                    double extend = 0.0, int samples = 64);

}  // namespace divcam::rails
