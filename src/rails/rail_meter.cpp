#include "divcam/rails/rail_meter.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <opencv2/core.hpp>

#include "divcam/core/error.hpp"
#include "divcam/core/median.hpp"
#include "divcam/model/circle.hpp"
#include "divcam/model/division.hpp"
#include "divcam/model/homogeneous.hpp"
#include "bends.hpp"
#include "center_hough.hpp"
#include "head_widths.hpp"
#include "rail_fit.hpp"
#include "ridge_detector.hpp"
#include "sleepers.hpp"
#include "spacing_change.hpp"
#include "temporal_filter.hpp"
#include "thin_heads.hpp"
#include "track_selection.hpp"
#include "vanishing_search.hpp"

namespace divcam::rails {
namespace {

RailFitOptions widened(RailFitOptions options, double band_px) {
  options.gate_px = std::max(options.gate_px, band_px);
  return options;
}

// The median distance (pixels) of a few of `rail`'s points to `other`'s arc.
double median_gap_px(const Rail& rail, const Rail& other, const model::Normalization& normalization, double alpha) {
  std::vector<double> gaps;
  const std::size_t step = std::max<std::size_t>(1, rail.points_px.size() / 25);
  for (std::size_t i = 0; i < rail.points_px.size(); i += step) {
    const auto distance = model::signed_distance_to_distorted_line(
        other.line, alpha, normalization.to_normalized(rail.points_px[i]));
    gaps.push_back(distance ? std::abs(*distance) * normalization.pixels_per_unit()
                            : std::numeric_limits<double>::infinity());
  }
  return upper_median(gaps);
}

// The largest distance (pixels) of the hint's points to the rail's arc.
double hint_gap_px(const RailHint& hint, const Rail& rail, const model::Normalization& normalization, double alpha) {
  double worst = 0.0;
  for (const cv::Point2d& p : hint.points) {
    const auto distance =
        model::signed_distance_to_distorted_line(rail.line, alpha, normalization.to_normalized({p.x, p.y}));
    worst = std::max(worst, distance ? std::abs(*distance) * normalization.pixels_per_unit()
                                     : std::numeric_limits<double>::infinity());
  }
  return worst;
}

// Sets the pixels of `mask` within `half_width` of the polyline (cv::polylines with a
// thickness allocates per call).
void mark_band(cv::Mat& mask, const std::vector<cv::Point>& polyline, double half_width) {
  for (std::size_t i = 0; i + 1 < polyline.size(); ++i) {
    const model::Vec2 a(polyline[i].x, polyline[i].y), b(polyline[i + 1].x, polyline[i + 1].y);
    const model::Vec2 ab = b - a;
    const double length2 = ab.squaredNorm();
    const int u0 = std::max(0, static_cast<int>(std::floor(std::min(a.x(), b.x()) - half_width)));
    const int u1 = std::min(mask.cols - 1, static_cast<int>(std::ceil(std::max(a.x(), b.x()) + half_width)));
    const int v0 = std::max(0, static_cast<int>(std::floor(std::min(a.y(), b.y()) - half_width)));
    const int v1 = std::min(mask.rows - 1, static_cast<int>(std::ceil(std::max(a.y(), b.y()) + half_width)));
    for (int v = v0; v <= v1; ++v) {
      unsigned char* row = mask.ptr<unsigned char>(v);
      for (int u = u0; u <= u1; ++u) {
        const model::Vec2 ap = model::Vec2(u, v) - a;
        const double t = length2 > 0.0 ? std::clamp(ap.dot(ab) / length2, 0.0, 1.0) : 0.0;
        if ((ap - t * ab).squaredNorm() <= half_width * half_width) row[u] = 255;
      }
    }
  }
}

// The spread (2nd to 98th percentile, grey levels) of the lower half of the frame, where
// the ground is for a camera looking along the track; every 4th pixel of every 4th row.
int ground_grey_range(const cv::Mat& grey) {
  std::array<int, 256> histogram{};
  int count = 0;
  for (int v = grey.rows / 2; v < grey.rows; v += 4) {
    const unsigned char* row = grey.ptr<unsigned char>(v);
    for (int u = 0; u < grey.cols; u += 4, ++count) ++histogram[row[u]];
  }
  auto percentile = [&](int rank) {
    int level = 0;
    for (int seen = histogram[0]; seen <= rank && level < 255; seen += histogram[++level]) {
    }
    return level;
  };
  return percentile(count * 98 / 100) - percentile(count * 2 / 100);
}

// The ridge detector's min_gradient is set for a ground that spans kReferenceGroundRange
// grey levels or more (daylight: 88-167 on the Norway cab video, 111 on the Pilsen frame,
// 60 on the renders). In an underexposed frame every edge is weaker by the same factor,
// so the threshold scales down with the ground's span, to kMinGradientScale of it. Noise
// widens the span, so a noisy dark frame keeps more of its threshold. The scale stops at
// a span of kLowContrastRange: a frame below it without four rails is flagged
// low_contrast (night, fog), its heads a few quantisation steps above the ballast.
constexpr double kReferenceGroundRange = 60.0;
constexpr double kLowContrastRange = 9.0;
constexpr double kMinGradientScale = kLowContrastRange / kReferenceGroundRange;

constexpr double kMinTrackedSupport = 0.7;
// measure_near_parts: the rails' straight parts reach kStraightPartDepths times the depth of
// the camera's rails' nearest point; those two rails curve ahead when the ground points
// beyond (up to kStraightPartDepths times farther again, within track_band_px of the near
// part's arc, at least kMinFarPoints) lie more than kCurveAheadPx off that arc in the
// median, both rails' to one side. Ridge centers count where the heads image at least
// kMinHeadPx wide (thin_heads.hpp).
constexpr double kStraightPartDepths = 3.0;
constexpr double kCurveAheadPx = 0.75;
constexpr std::size_t kMinFarPoints = 10;

// Inside the bands about tracked rails a head's edges need half the full search's
// gradient: the band already says where the rail runs, and the threshold that keeps the
// whole frame's texture out drops a head whose weaker edge fades (a head barely brighter
// than the ballast on its far side, beside its own dark shadow: the left track of the
// Norway cab video, which the full search then sees only as that shadow).
constexpr float kBandGradientRatio = 0.5f;

constexpr double kSleeperPeriodRatio = 1.5;
// The camera track's recent sleeper period stands in once this many frames measured it.
constexpr std::size_t kMinSleeperPeriods = 3;

}  // namespace

std::vector<std::string> flag_names(std::uint32_t flags) {
  std::vector<std::string> names;
  if (flags & kFewerThanFourRails) names.emplace_back("fewer_than_four_rails");
  if (flags & kNotConcurrent) names.emplace_back("not_concurrent");
  if (flags & kNonPositiveQ) names.emplace_back("non_positive_q");
  if (flags & kSigmaTooLarge) names.emplace_back("sigma_too_large");
  if (flags & kOutOfRange) names.emplace_back("out_of_range");
  if (flags & kUnequalGauges) names.emplace_back("unequal_gauges");
  if (flags & kNoSleepers) names.emplace_back("no_sleepers");
  if (flags & kLowContrast) names.emplace_back("low_contrast");
  if (flags & kWideRidge) names.emplace_back("wide_ridge");
  if (flags & kCurved) names.emplace_back("curved");
  if (flags & kNotParallel) names.emplace_back("not_parallel");
  return names;
}

std::string flag_text(std::uint32_t flags) {
  std::string text;
  for (const std::string& name : flag_names(flags)) text += (text.empty() ? "" : ", ") + name;
  return text;
}

std::optional<OptionProblem> check_options(const RailMeterOptions& options) {
  const SelectionOptions& s = options.selection;
  const auto text = [](double value) {
    char out[32];
    std::snprintf(out, sizeof out, "%g", value);
    return std::string(out);
  };
  const auto problem = [&](std::string option, std::string message, double got) {
    return OptionProblem{std::move(option), std::move(message) + ", got " + text(got)};
  };
  if (!(s.gauge_m > 0.0) || !std::isfinite(s.gauge_m))
    return problem("gauge_m", "must be a positive length", s.gauge_m);
  if (!(s.min_distance_m > s.gauge_m))
    return problem("min_distance_m", "must exceed the gauge (" + text(s.gauge_m) + ")", s.min_distance_m);
  if (!(s.max_distance_m > s.min_distance_m))
    return problem("max_distance_m", "must exceed min_distance_m (" + text(s.min_distance_m) + ")",
                   s.max_distance_m);
  if (!(s.max_roll_deg >= 0.0 && s.max_roll_deg <= 90.0))
    return problem("max_roll_deg", "must be in [0, 90] degrees (90: no equal-gauge check)", s.max_roll_deg);
  if (!(options.max_neighbour_width_ratio >= 1.0))
    return problem("max_neighbour_width_ratio", "must be at least 1", options.max_neighbour_width_ratio);
  if (!(options.max_sigma_m >= 0.0))
    return problem("max_sigma_m", "must be a length >= 0", options.max_sigma_m);
  if (options.roll_deg && !(std::abs(*options.roll_deg) <= 45.0))
    return problem("roll_deg", "must be within [-45, 45] degrees", *options.roll_deg);
  if (options.track_width && !(*options.track_width > 0.0 && std::isfinite(*options.track_width)))
    return problem("track_width", "must be a positive number", *options.track_width);
  if (options.track_width && !options.roll_deg)  // a width is measured along the transversal of one roll
    return OptionProblem{"track_width", "holds only with the roll it was learnt at: set roll_deg too"};
  if (options.sleeper_period_u && !(*options.sleeper_period_u > 0.0 && std::isfinite(*options.sleeper_period_u)))
    return problem("sleeper_period_u", "must be a positive number", *options.sleeper_period_u);
  if (!(options.track_width_tolerance > 0.0))
    return problem("track_width_tolerance", "must be > 0", options.track_width_tolerance);
  if (!(options.track_width_ratio_tolerance > 0.0))
    return problem("track_width_ratio_tolerance", "must be > 0", options.track_width_ratio_tolerance);
  if (!(options.roll_tolerance_deg > 0.0))
    return problem("roll_tolerance_deg", "must be > 0", options.roll_tolerance_deg);
  if (!options.rails.empty() && options.rails.size() != 4)
    return OptionProblem{"rails", "(hints) must name all four rails, got " + std::to_string(options.rails.size())};
  for (const RailHint& hint : options.rails)
    if (hint.points.empty()) return OptionProblem{"rails", "(hints) need at least one pixel position each"};
  return std::nullopt;
}

// The meter's stages, their work buffers and what tracking carries from frame to frame.
struct RailMeter::Impl {
  Impl(const model::Normalization& normalization, double alpha, const RailMeterOptions& options);
  void measure(const cv::Mat& grey, Measurement& out);
  std::vector<Rail> lines(const cv::Mat& grey);
  std::vector<Rail> straight_lines(const cv::Mat& grey);
  void reset();

  // A tracked rail: its line and the stretch of it the points covered (arc_range).
  struct Tracked {
    model::Vec3 line;
    double low, high;
    std::size_t support;  // ridge points of the rail when a full search last found it
    Polarity polarity;
  };
  // Checks the frame and scales the ridge detector's threshold to its contrast.
  void begin_frame(const cv::Mat& grey);
  std::vector<Rail> search(const cv::Mat& grey);
  std::vector<Rail> all_lines(const cv::Mat& grey);
  std::vector<Rail> keep_distinct(std::vector<Rail> found, double widths) const;

  bool follow(const cv::Mat& grey, std::vector<Rail>& rails);
  // When the four `rails` (in order across, the camera's track on `reference_side`) reach
  // beyond a curve ahead or where their heads thin, the pair measured on their near parts
  // (fitted into `near_parts`) into `pair` and `selection`, if it passes every check:
  // without the thin heads, else through a curve with them (a stretch too short holds too
  // few points). Whether the camera's track curves ahead; std::nullopt, with `pair` and
  // `selection` left alone, otherwise.
  std::optional<bool> measure_near_parts(const cv::Mat& grey, std::span<const Rail> rails, int reference_side,
                                         std::array<Rail, 4>& near_parts, PairMeasurement& pair,
                                         TrackSelection& selection);
  // measure_near_parts for the frame's measured pair: on success `rails` become the near
  // parts and the whole arcs go to followed_, for the next frame's bands. Whether the
  // camera's track curves ahead.
  bool take_near_parts(const cv::Mat& grey, std::vector<Rail>& rails, int reference_side, PairMeasurement& pair,
                       TrackSelection& selection);
  // The four rails measured as one pair into `pair` (its track indices left alone), the
  // camera's track on `reference_side`, with its sleepers and head widths.
  TrackSelection measure_pair(const cv::Mat& grey, std::span<const Rail> rails, int reference_side,
                              PairMeasurement& pair);
  // Whether the candidates show a curve or points ahead (kCurved); `found` gets the bends
  // found when they do, and is emptied when they do not.
  bool bends(std::span<const Rail> candidates, std::vector<Bend>& found) const;
  // The measurement's flags and distance, those of its measured pair (described when it was
  // picked), for the rails in `out` ordered by `selection`; the filter and the tracking.
  void assess(const std::optional<TrackSelection>& selection, Measurement& out);
  // The rails of the pair to measure, moved from `candidates` into out.rails (the other
  // tracks' into out.other_rails, the pairs, described, into out.pairs), in the order across.
  std::optional<TrackSelection> pick(const cv::Mat& grey, std::vector<Rail>& candidates, Measurement& out);
  // The sleepers of the camera's track, measured once a frame: the repeat every neighbour
  // must show. Without a period in the frame `recent` stands in (sleeper_period_u, else the
  // median of the measured frames'): a neighbour must then not repeat at another spacing
  // (lacks_sleepers).
  struct OwnSleepers {
    model::Vec3 vanishing = model::Vec3::Zero();  // every strip's rows are taken about it
    std::optional<double> period;                 // in u (sleepers.hpp)
    std::optional<double> recent;
  };
  OwnSleepers own_sleepers(const cv::Mat& grey, const model::Vec3& left, const model::Vec3& right,
                           const model::Vec3& vanishing);
  // `reference_side`: which of the selection's two tracks is the camera's, 0 left, 1 right,
  // or kNeitherSide for a pair beside it; each other track is checked against the camera's.
  static constexpr int kNeitherSide = -1;
  // sigma is hypot(lines_sigma_m, spread_m): the lines' noise and the spacing's change
  // across the view.
  std::uint32_t flags_of(const cv::Mat& grey, std::span<const Rail> rails, const TrackSelection& selection,
                         double lines_sigma_m, double spread_m, int reference_side, const OwnSleepers& own,
                         const std::optional<std::array<double, 2>>& widths);
  // A tracked pair's kNoSleepers, cleared for up to sleeper_gap_frames frames in a row.
  void forgive_sleeper_gap(PairMeasurement& pair);
  // Of the selection's track on `side` (0 left, 1 right): no sleepers where the camera's
  // track shows them, a rail over max_neighbour_width_ratio times as wide as the camera's
  // (given to head_widths_ once a frame, with its sleepers).
  bool lacks_sleepers(const cv::Mat& grey, std::span<const Rail> rails, const TrackSelection& selection, int side,
                      const OwnSleepers& own);
  bool has_wide_ridge(std::span<const Rail> rails, const TrackSelection& selection, int side);
  // A pair's flags and numbers from its four rails (its track indices left alone).
  void describe(const cv::Mat& grey, std::span<const Rail> rails, const TrackSelection& selection, int reference_side,
                const OwnSleepers& own, PairMeasurement& pair);
  std::optional<double> roll_prior() const;

  model::Normalization normalization_;
  double alpha_;
  RailMeterOptions options_;
  RidgeDetector ridges_;
  CenterHough hough_;
  RailFitter fitter_;
  RailFitter tracker_;  // the same fit with the gate widened to the tracking band (follow)
  SleeperProbe sleepers_;
  HeadWidths head_widths_;
  ThinHeads thin_heads_;
  MedianFilter filter_;
  MedianFilter roll_;  // gauge_tilt_deg of the measured frames
  // The sleeper periods of the camera's track in the measured frames (a fixed camera over
  // one kind of track keeps it: u is depth over the camera's height and focal length), and
  // the period of the frame being measured.
  MedianFilter sleeper_periods_;
  std::optional<double> frame_sleeper_period_;
  cv::Mat region_mask_, band_mask_;
  int ground_range_ = 0;         // of the frame being measured, grey levels (ground_grey_range)
  float gradient_scale_ = 1.0f;  // its share of the ridge detector's threshold
  // Ridge points of one polarity with their normalised positions: a rail is fitted to
  // points of one kind (a bright head's dark shadow beside it is another line).
  struct Points {
    Polarity polarity;
    std::vector<RidgePoint> ridges;
    std::vector<model::Vec2> normalized;
    std::vector<model::Vec3> scene;  // undistorted (Eq. 3), homogeneous: ground_'s only
  };
  // The detected points by polarity (those ridges_ looks for), all of them and those below
  // the vanishing point.
  void split(const RailFitter& fitter);
  // ground_: those of points_ below the vanishing point (scene plane, homogeneous), with
  // their scene positions; all of them without one (a full search that found none) or
  // with one far from the image.
  void keep_ground(const std::optional<model::Vec3>& vanishing);
  std::vector<RidgePoint> detected_;
  std::array<Points, 2> points_{Points{Polarity::bright, {}, {}, {}}, Points{Polarity::dark, {}, {}, {}}};
  std::array<Points, 2> ground_{Points{Polarity::bright, {}, {}, {}}, Points{Polarity::dark, {}, {}, {}}};
  std::vector<cv::Point> polyline_;
  std::array<Tracked, 4> tracked_;  // the four rails of the last good frame, in order
  // take_near_parts and measure_near_parts: the whole arcs of a frame measured on near
  // parts, the near parts fitted, and the points of one rail's near part (its ridges and
  // their normalised positions) and the offsets of its far points; whether this frame's
  // rails are near parts.
  std::array<Rail, 4> followed_, near_parts_;
  bool near_parts_taken_ = false;
  std::vector<Rail> pair_rails_;  // pick: one pair's four rails, and their near parts
  std::array<Rail, 4> pair_near_parts_;
  std::vector<RidgePoint> near_ridges_;
  std::vector<model::Vec2> near_normalized_;
  std::vector<double> far_offsets_;
  bool locked_ = false;  // tracked_ holds the rails of a frame with a distance
  int tracked_reference_ = 0;  // the camera's track in the tracked pair: 0 left, 1 right
  std::size_t frames_without_sleepers_ = 0;  // tracked frames in a row flagged kNoSleepers
  std::size_t frames_without_distance_ = 0;  // frames in a row since the last with a distance
  // The next frame looks for the rails about tracked_ first: for up to track_gap_frames
  // frames in a row without a distance, the rails are still where the last distance found them.
  bool tracking() const { return locked_ && frames_without_distance_ <= options_.track_gap_frames; }
};

RailMeter::RailMeter(const model::Normalization& normalization, double alpha, const RailMeterOptions& options)
    : impl_(std::make_unique<Impl>(normalization, alpha, options)) {}
RailMeter::RailMeter(RailMeter&&) noexcept = default;
RailMeter& RailMeter::operator=(RailMeter&&) noexcept = default;
RailMeter::~RailMeter() = default;

void RailMeter::measure(const cv::Mat& grey, Measurement& out) { impl_->measure(grey, out); }
std::vector<Rail> RailMeter::lines(const cv::Mat& grey) { return impl_->lines(grey); }
std::vector<Rail> RailMeter::straight_lines(const cv::Mat& grey) { return impl_->straight_lines(grey); }
void RailMeter::reset() { impl_->reset(); }
const model::Normalization& RailMeter::normalization() const { return impl_->normalization_; }
double RailMeter::alpha() const { return impl_->alpha_; }
const RailMeterOptions& RailMeter::options() const { return impl_->options_; }

RailMeter::Impl::Impl(const model::Normalization& normalization, double alpha, const RailMeterOptions& options)
    : normalization_(normalization),
      alpha_(alpha),
      options_(options),
      ridges_(options.ridges),
      hough_(normalization_, alpha, options.hough),
      fitter_(normalization_, alpha, options.fit),
      tracker_(normalization_, alpha, widened(options.fit, options.track_band_px)),
      sleepers_(normalization_, alpha, options.sleepers),
      filter_(options.filter_window),
      roll_(std::max<std::size_t>(options.roll_prior_frames, 1)),
      sleeper_periods_(std::max<std::size_t>(options.roll_prior_frames, 1)) {
  const int width = normalization.width(), height = normalization.height();
  if (width < 8 || height < 8)
    throw Error("rail measurement needs frames of at least 8x8 pixels, got " + std::to_string(width) + "x" +
                std::to_string(height));
  if (!std::isfinite(alpha)) throw Error("alpha must be a finite number");
  if (const auto problem = check_options(options)) throw Error(problem->option + " " + problem->message);
  if (!options.regions.empty()) {
    region_mask_ = cv::Mat::zeros(height, width, CV_8UC1);
    for (const cv::Rect& region : options.regions) {
      const cv::Rect clipped = region & cv::Rect(0, 0, width, height);
      if (clipped.empty()) throw Error("a search region lies outside the image");
      region_mask_(clipped).setTo(255);
    }
  }
}

void RailMeter::Impl::reset() {
  locked_ = false;
  frames_without_distance_ = frames_without_sleepers_ = 0;
  filter_.clear();
  roll_.clear();
  sleeper_periods_.clear();
}

Measurement RailMeter::measure(const cv::Mat& grey) {
  Measurement m;
  measure(grey, m);
  return m;
}

void RailMeter::Impl::begin_frame(const cv::Mat& grey) {
  if (grey.type() != CV_8UC1)
    throw Error("RailMeter::measure needs an 8-bit grey frame, got OpenCV type " + std::to_string(grey.type()));
  if (grey.cols != normalization_.width() || grey.rows != normalization_.height())
    throw Error("frame is " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) + ", the meter was set up for " +
                std::to_string(normalization_.width()) + "x" + std::to_string(normalization_.height()));
  ground_range_ = ground_grey_range(grey);
  gradient_scale_ = static_cast<float>(std::clamp(ground_range_ / kReferenceGroundRange, kMinGradientScale, 1.0));
}

std::vector<Rail> RailMeter::Impl::lines(const cv::Mat& grey) {
  begin_frame(grey);
  return search(grey);
}

std::vector<Rail> RailMeter::Impl::straight_lines(const cv::Mat& grey) {
  begin_frame(grey);
  return all_lines(grey);
}

void RailMeter::Impl::measure(const cv::Mat& grey, Measurement& out) {
  begin_frame(grey);
  out.bends.clear();
  near_parts_taken_ = false;
  frame_sleeper_period_.reset();
  const bool follow_first = tracking();
  if (options_.track && follow_first && follow(grey, out.rails)) {
    out.tracked = true;
    out.other_rails.clear();
    out.pairs.assign(1, PairMeasurement{});
    out.pairs[0].right_track = 1;
    out.measured_pair = 0;
    out.reference_track = tracked_reference_;
    TrackSelection selection = measure_pair(grey, out.rails, tracked_reference_, out.pairs[0]);
    out.curve_ahead = take_near_parts(grey, out.rails, tracked_reference_, out.pairs[0], selection);
    forgive_sleeper_gap(out.pairs[0]);
    assess(selection, out);
    if (out.ok) return;
  }
  near_parts_taken_ = false;
  frame_sleeper_period_.reset();
  std::vector<Rail> candidates = search(grey);
  std::optional<TrackSelection> selection = pick(grey, candidates, out);
  out.tracked = out.curve_ahead = false;
  if (selection) {
    PairMeasurement& pair = out.pairs[static_cast<std::size_t>(out.measured_pair)];
    const int side = out.reference_track == pair.left_track    ? 0
                     : out.reference_track == pair.right_track ? 1
                                                               : kNeitherSide;
    if (side != kNeitherSide) out.curve_ahead = take_near_parts(grey, out.rails, side, pair, *selection);
  }
  assess(selection, out);
  if (out.ok) return;
  if (follow_first) ++frames_without_distance_;
  if (!(out.flags & kFewerThanFourRails)) return;
  if (ground_range_ < kLowContrastRange)
    out.flags |= kLowContrast;
  else if (bends(candidates, out.bends))
    out.flags |= kCurved;
}

// Tracks curve as a whole: both rails of a track, and the tracks beside it, bend the same
// way; a platform's edge or the top of a wall meeting a building turns once. So two bends to
// one side make a curve, or one of the camera's own rails bending (on a single track the
// other rail's far part may be lost in the ballast).
bool RailMeter::Impl::bends(std::span<const Rail> candidates, std::vector<Bend>& found) const {
  const double gate = options_.fit.gate_px;
  const model::DivisionModel lens(alpha_);
  int right = 0, left = 0;
  bool curve = false;
  for (const Rail& rail : candidates) {
    if (!on_lower_half(rail, normalization_)) continue;
    const std::size_t k = rail.polarity == Polarity::dark;
    const Continuation c = continuation(rail, ground_[k].ridges, ground_[k].scene, normalization_, alpha_, gate);
    if (!bends_away(c, 2.0 * gate)) continue;
    const auto from = lens.distort(c.start), to = lens.distort(c.end);  // Eq. 6
    if (!from || !to) continue;
    const model::Vec2 a = normalization_.to_pixel(*from), b = normalization_.to_pixel(*to);
    found.push_back({rail, {a.x(), a.y()}, {b.x(), b.y()}});
    if (enters_bottom_middle(rail, normalization_) || ++(c.offset_px > 0.0 ? right : left) >= 2) curve = true;
  }
  if (!curve) found.clear();
  return curve;
}

void RailMeter::Impl::keep_ground(const std::optional<model::Vec3>& vanishing) {
  const bool near = vanishing && near_image(*vanishing);
  const double horizon = near ? vanishing->y() / vanishing->z() : 0.0;
  for (std::size_t k = 0; k < points_.size(); ++k) {
    const Points& all = points_[k];
    Points& ground = ground_[k];
    ground.ridges.clear();
    ground.normalized.clear();
    ground.scene.clear();
    for (std::size_t i = 0; i < all.ridges.size(); ++i) {
      const model::Vec3 xi = model::undistort_homogeneous(all.normalized[i], alpha_);
      if (!near || xi.y() / xi.z() > horizon) {
        ground.ridges.push_back(all.ridges[i]);
        ground.normalized.push_back(all.normalized[i]);
        ground.scene.push_back(xi);
      }
    }
  }
}

void RailMeter::Impl::split(const RailFitter& fitter) {
  for (Points& set : points_) set.ridges.clear();
  for (const RidgePoint& point : detected_) points_[point.polarity == Polarity::dark].ridges.push_back(point);
  for (Points& set : points_) fitter.normalize(set.ridges, set.normalized);
}

std::vector<Rail> RailMeter::Impl::all_lines(const cv::Mat& grey) {
  ridges_.detect(grey, region_mask_, detected_, gradient_scale_);
  split(fitter_);
  std::vector<Rail> found;
  for (const Points& set : points_)
    for (const HoughPeak& peak : hough_.peaks(set.ridges))
      if (auto rail = fitter_.refine(peak.line, set.ridges, set.normalized)) {
        rail->polarity = set.polarity;
        found.push_back(std::move(*rail));
      }
  return keep_distinct(std::move(found), 4.0);
}

std::vector<Rail> RailMeter::Impl::search(const cv::Mat& grey) {
  std::vector<Rail> distinct = all_lines(grey);
  const auto vanishing = common_vanishing_point(distinct, normalization_, alpha_, options_.selection);
  if (!vanishing) {
    keep_ground(std::nullopt);  // no horizon to keep the points below (bends looks there)
    return distinct;
  }
  // Rails lie on the ground: once their vanishing point is known, every line is gathered
  // again from the points below it alone (a line through it would otherwise take edges of
  // the sky on its far side), from the same seeds and from the fainter lines that meet there.
  keep_ground(*vanishing);
  std::vector<Rail> found;
  for (const Points& ground : ground_) {
    std::vector<model::Vec3> seeds = lines_through(*vanishing, ground.ridges, ground.normalized, alpha_);
    for (const Rail& rail : distinct)
      if (rail.polarity == ground.polarity) seeds.push_back(rail.line);
    for (const model::Vec3& seed : seeds)
      if (auto rail = fitter_.refine(seed, ground.ridges, ground.normalized)) {
        rail->polarity = ground.polarity;
        found.push_back(std::move(*rail));
      }
  }
  return keep_distinct(std::move(found), 2.0);
}

// Several seeds may refine to the same rail: the stronger arc of those whose points lie
// within `widths` head widths of each other. Four take the two bright strips of a grooved
// tram rail for one line (one line's evidence of alpha); two keep apart the two rails of a
// far track, which converge to within four widths over much of their length.
std::vector<Rail> RailMeter::Impl::keep_distinct(std::vector<Rail> found, double widths) const {
  std::stable_sort(found.begin(), found.end(), stronger);
  std::vector<Rail> distinct;
  for (Rail& rail : found) {
    const bool duplicate = std::any_of(distinct.begin(), distinct.end(), [&](const Rail& kept) {
      const double same_rail_px = std::max(2.0 * options_.fit.final_gate_px, widths * std::min(rail.width_px, kept.width_px));
      return median_gap_px(rail, kept, normalization_, alpha_) < same_rail_px;
    });
    if (!duplicate) distinct.push_back(std::move(rail));
  }
  return distinct;
}

// Only bands around the tracked arcs are searched; a rail missing from its band, or left
// with less than kMinTrackedSupport of the ridge points the full search found on it (the
// rail moved out of its band: a fit to what remains is biased), fails the follow; the
// bands' points are found at kBandGradientRatio of the full search's threshold, so a
// faint rail keeps its support there more easily than a full search finds it. Each
// rail is first fitted with the full search's gate about its last arc: the tracker's gate,
// as wide as the band, lets a companion line a few pixels away (a head's shadow, a guard
// rail, a platform's edge) into its first iterations, which then settle between the two
// with part of the rail's points. The wide gate is for a rail that moved farther.
bool RailMeter::Impl::follow(const cv::Mat& grey, std::vector<Rail>& rails) {
  band_mask_.create(grey.size(), CV_8UC1);  // continuous; Mat::setTo would allocate
  std::fill(band_mask_.data, band_mask_.data + band_mask_.total(), 0);
  for (const Tracked& rail : tracked_) {
    arc_polyline(rail.line, rail.low, rail.high, normalization_, alpha_, 0.1, 64, polyline_);
    mark_band(band_mask_, polyline_, options_.track_band_px);
  }
  if (!region_mask_.empty())
    for (std::size_t i = 0; i < band_mask_.total(); ++i) band_mask_.data[i] &= region_mask_.data[i];
  ridges_.detect(grey, band_mask_, detected_, kBandGradientRatio * gradient_scale_);
  split(tracker_);
  // The bands reach past the ends of the rails' points; beyond the vanishing point they
  // would take the sky's and the hills' edges along the arcs' continuation.
  keep_ground(tracked_[0].line.cross(tracked_[3].line));
  rails.resize(4);
  for (std::size_t k = 0; k < 4; ++k) {
    const Points& set = ground_[tracked_[k].polarity == Polarity::dark];
    const double needed = kMinTrackedSupport * static_cast<double>(tracked_[k].support);
    const auto supported = [&] { return static_cast<double>(rails[k].points_px.size()) >= needed; };
    const bool near = fitter_.refine(tracked_[k].line, set.ridges, set.normalized, rails[k]) && supported();
    if (!near && !(tracker_.refine(tracked_[k].line, set.ridges, set.normalized, rails[k]) && supported())) return false;
    rails[k].polarity = set.polarity;
  }
  return true;
}

// Two things end the part of a rail worth fitting. A curve ahead bends the far part of
// every rail to one side, while the near part stays straight on the ground and so a circle
// in the image (Eq. 8-10); a fit to the whole arc settles between the two, off both, with
// residuals that run together (a large sigma). So each of the camera's own rails is
// fitted on its near part alone: where the far points of both lie to one side of it by
// more than kCurveAheadPx, the track curves. A head thinning with depth, or a far part
// lost in clutter, moves the far points of one rail, not the camera's two rails the same
// way; a rail's neighbours (its track's other rail, a guard rail) lie on opposite sides
// for the two. And far away the heads image narrower than kMinHeadPx, where their ridge
// centers leave the center line. The four rails are then measured on one stretch of
// ground that ends at the nearer of the two ends.
std::optional<bool> RailMeter::Impl::measure_near_parts(const cv::Mat& grey, std::span<const Rail> rails,
                                                        int reference_side, std::array<Rail, 4>& near_parts,
                                                        PairMeasurement& pair, TrackSelection& selection) {
  if (!options_.rails.empty()) return std::nullopt;  // the user's four rails are measured as given
  const model::Vec3 vanishing = rails[0].line.cross(rails[3].line);
  if (!(std::abs(vanishing.z()) > 0.0)) return std::nullopt;
  const double horizon = vanishing.y() / vanishing.z();
  // How far below the horizon a ground point lies on the scene plane: the inverse of its
  // depth on level ground, for every rail alike (a roll of a degree tilts it by a few per
  // cent across the tracks); 0 for a point beyond the lens's circle C_alpha.
  const auto rise = [&](const model::Vec3& xi) { return xi.z() > 0.0 ? xi.y() / xi.z() - horizon : 0.0; };
  const std::size_t own = 2 * static_cast<std::size_t>(reference_side);
  double nearest = 0.0;  // of the camera's rails' points
  for (std::size_t k = own; k < own + 2; ++k)
    for (const model::Vec2& p : rails[k].points_px)
      nearest = std::max(nearest, rise(model::undistort_homogeneous(normalization_.to_normalized(p), alpha_)));
  const double least = nearest / kStraightPartDepths;  // the near parts' far end
  if (!(least > 0.0)) return std::nullopt;
  // The rise below which the heads image narrower than kMinHeadPx: the camera's track's
  // gauge on a row of the scene plane grows with the rise (its rails meet on the horizon),
  // and a head is kHeadWidthM of it.
  const auto column = [&](const model::Vec3& line, double row) { return -(line.y() * row + line.z()) / line.x(); };
  const double gauge = std::abs(column(rails[own + 1].line, horizon + nearest) - column(rails[own].line, horizon + nearest));
  const double head_px_per_rise =
      gauge / nearest * kHeadWidthM / options_.selection.gauge_m * normalization_.pixels_per_unit();
  const double thin = head_px_per_rise > 0.0 ? kMinHeadPx / head_px_per_rise : 0.0;
  // Rail k's near part fitted into near_parts[k].
  const auto fit_near_part = [&](std::size_t k, double least) {
    const Points& set = ground_[rails[k].polarity == Polarity::dark];
    near_ridges_.clear();
    near_normalized_.clear();
    for (std::size_t i = 0; i < set.ridges.size(); ++i)
      if (rise(set.scene[i]) >= least) {
        near_ridges_.push_back(set.ridges[i]);
        near_normalized_.push_back(set.normalized[i]);
      }
    if (!fitter_.refine(rails[k].line, near_ridges_, near_normalized_, near_parts[k])) return false;
    near_parts[k].polarity = rails[k].polarity;
    return true;
  };
  // The median offset (pixels, to the image's right) from rail k's near part's arc of the
  // ground points beyond it, up to kStraightPartDepths times farther again (nearer the
  // vanishing point the other rails come within the band) and within track_band_px;
  // std::nullopt for fewer than kMinFarPoints.
  const auto far_offset = [&](std::size_t k) -> std::optional<double> {
    const model::Vec3& line = near_parts[k].line;
    const double rightwards = (line.x() > 0.0 ? 1.0 : -1.0) * normalization_.pixels_per_unit();
    const Points& set = ground_[rails[k].polarity == Polarity::dark];
    far_offsets_.clear();
    for (std::size_t i = 0; i < set.ridges.size(); ++i) {
      const double r = rise(set.scene[i]);
      if (r >= least || r < least / kStraightPartDepths) continue;
      const auto offset = model::signed_distance_to_distorted_line(line, alpha_, set.normalized[i]);
      if (offset && std::abs(*offset) * normalization_.pixels_per_unit() <= options_.track_band_px)
        far_offsets_.push_back(rightwards * *offset);
    }
    if (far_offsets_.size() < kMinFarPoints) return std::nullopt;
    const auto middle = far_offsets_.begin() + static_cast<std::ptrdiff_t>(far_offsets_.size() / 2);
    std::nth_element(far_offsets_.begin(), middle, far_offsets_.end());
    return *middle;
  };
  std::array<double, 2> offsets{};
  for (std::size_t side = 0; side < 2; ++side) {
    const auto offset = fit_near_part(own + side, least) ? far_offset(own + side) : std::nullopt;
    if (!offset) return std::nullopt;
    offsets[side] = *offset;
  }
  const bool bends = (offsets[0] > kCurveAheadPx && offsets[1] > kCurveAheadPx) ||
                     (offsets[0] < -kCurveAheadPx && offsets[1] < -kCurveAheadPx);
  // Without a curve the rails are fitted again only when one reaches where the heads thin.
  double farthest = nearest;
  for (std::size_t k = 0; k < 4; ++k)
    for (const model::Vec2& p : rails[k].points_px)
      farthest = std::min(farthest, rise(model::undistort_homogeneous(normalization_.to_normalized(p), alpha_)));
  // The far ends to try, nearer first.
  std::array<double, 2> ends{};
  std::size_t tries = 0;
  if (bends) {
    ends[tries++] = std::max(least, thin);
    if (thin > least) ends[tries++] = least;
  } else if (farthest < thin) {
    ends[tries++] = thin;
  }
  for (std::size_t t = 0; t < tries; ++t) {
    bool fitted = true;
    for (std::size_t k = 0; k < 4 && fitted; ++k) fitted = fit_near_part(k, ends[t]);
    if (!fitted) continue;
    PairMeasurement near = pair;
    const TrackSelection measured = measure_pair(grey, near_parts, reference_side, near);
    if (!near.ok) continue;
    pair = near;
    selection = measured;
    return bends;
  }
  return std::nullopt;
}

bool RailMeter::Impl::take_near_parts(const cv::Mat& grey, std::vector<Rail>& rails, int reference_side,
                                      PairMeasurement& pair, TrackSelection& selection) {
  const std::optional<bool> curve_ahead = measure_near_parts(grey, rails, reference_side, near_parts_, pair, selection);
  if (!curve_ahead) return false;
  for (std::size_t k = 0; k < 4; ++k) {
    std::swap(followed_[k], rails[k]);
    std::swap(rails[k], near_parts_[k]);
  }
  near_parts_taken_ = true;
  return *curve_ahead;
}

TrackSelection RailMeter::Impl::measure_pair(const cv::Mat& grey, std::span<const Rail> rails, int reference_side,
                                            PairMeasurement& pair) {
  const TrackSelection selection = measure_tracks(rails, {0, 1, 2, 3}, normalization_, alpha_, options_.selection.gauge_m);
  const std::size_t own = 2 * static_cast<std::size_t>(reference_side);
  const OwnSleepers sleepers =
      own_sleepers(grey, rails[own].line, rails[own + 1].line, rails[0].line.cross(rails[3].line));
  head_widths_.set_reference(rails[own], rails[own + 1]);
  describe(grey, rails, selection, reference_side, sleepers, pair);
  return selection;
}

std::uint32_t RailMeter::Impl::flags_of(const cv::Mat& grey, std::span<const Rail> rails, const TrackSelection& selection,
                                  double lines_sigma_m, double spread_m, int reference_side, const OwnSleepers& own,
                                  const std::optional<std::array<double, 2>>& widths) {
  std::uint32_t flags = 0;
  const model::RailDistance& d = selection.distance;
  if (!d.ok()) {
    flags |= kNonPositiveQ;
  } else {
    // Named after the larger part of sigma: the lines' noise, or the spacing's change.
    if (!(std::hypot(lines_sigma_m, spread_m) <= options_.max_sigma_m))  // NaN too
      flags |= spread_m > lines_sigma_m ? kNotParallel : kSigmaTooLarge;
    if (d.distance < options_.selection.min_distance_m || d.distance > options_.selection.max_distance_m) flags |= kOutOfRange;
  }
  if (selection.concurrency_deg > options_.selection.max_concurrency_deg) flags |= kNotConcurrent;
  if (!options_.rails.empty()) return flags;  // the user's four rails
  for (int side = 0; side < 2; ++side) {
    if (side == reference_side) continue;
    if (lacks_sleepers(grey, rails, selection, side, own)) flags |= kNoSleepers;
    if (has_wide_ridge(rails, selection, side)) flags |= kWideRidge;
  }
  const std::optional<double> roll = roll_prior();
  if (!roll) {
    // The test find_tracks makes without priors, which a tracked pair has not been through.
    const double most = options_.selection.max_roll_deg;
    if (most < 90.0 && !(selection.gauge_tilt_deg && std::abs(*selection.gauge_tilt_deg) <= most)) flags |= kUnequalGauges;
    return flags;
  }
  if (options_.track_width) {
    // Both tracks have about the camera's track's width, and the same: the tests find_tracks makes.
    const double width = *options_.track_width, tolerance = options_.track_width_tolerance * width;
    if (!widths || !(std::abs((*widths)[0] - width) <= tolerance && std::abs((*widths)[1] - width) <= tolerance) ||
        !same_widths((*widths)[0], (*widths)[1], options_.track_width_ratio_tolerance))
      flags |= kUnequalGauges;
  } else if (!(selection.gauge_tilt_deg && std::abs(*selection.gauge_tilt_deg - *roll) <= options_.roll_tolerance_deg)) {
    flags |= kUnequalGauges;
  }
  return flags;
}

RailMeter::Impl::OwnSleepers RailMeter::Impl::own_sleepers(const cv::Mat& grey, const model::Vec3& left, const model::Vec3& right,
                                               const model::Vec3& vanishing) {
  OwnSleepers own{vanishing, std::nullopt, std::nullopt};
  if (!options_.rails.empty()) return own;  // the user's four rails are not checked
  if (options_.sleeper_period_u)
    own.recent = options_.sleeper_period_u;
  else if (options_.track && sleeper_periods_.size() >= kMinSleeperPeriods)
    own.recent = sleeper_periods_.value();
  if (!sleepers_.measure(grey, left, right, vanishing, roll_prior().value_or(0.0))) return own;
  own.period = sleepers_.repeat_u();
  if (own.period) frame_sleeper_period_ = own.period;
  return own;
}

void RailMeter::Impl::forgive_sleeper_gap(PairMeasurement& pair) {
  if (!(pair.flags & kNoSleepers)) {
    frames_without_sleepers_ = 0;
  } else if (++frames_without_sleepers_ <= options_.sleeper_gap_frames) {
    pair.flags &= ~kNoSleepers;
    pair.ok = pair.flags == 0;
  }
}

bool RailMeter::Impl::lacks_sleepers(const cv::Mat& grey, std::span<const Rail> rails, const TrackSelection& selection,
                               int side, const OwnSleepers& own) {
  if (!own.period && !own.recent) return false;
  auto line = [&](int k) -> const model::Vec3& { return rails[static_cast<std::size_t>(selection.rails[static_cast<std::size_t>(k)])].line; };
  const int first = 2 * side;
  const double least = options_.sleepers.min_correlation;
  if (!sleepers_.measure(grey, line(first), line(first + 1), own.vanishing, roll_prior().value_or(0.0))) return false;
  // The same spacing: a repeat at the period, or the neighbour's strongest within a factor
  // of kSleeperPeriodRatio of it (a peak's lag drifts with uneven spacing and with the trend
  // removal).
  const std::optional<double> theirs = sleepers_.repeat_u();
  const auto sleepers_at = [&](double period) {
    return sleepers_.correlation_at(period) >= least ||
           (theirs && *theirs < kSleeperPeriodRatio * period && period < kSleeperPeriodRatio * *theirs);
  };
  if (own.period) return !sleepers_at(*own.period);
  // The camera's track shows none in this frame (ballast over them, motion blur): a
  // neighbour that repeats at nothing passes, one that repeats at another spacing than its
  // recent one or twice that (a platform wall's panels, a fence) is no track.
  return theirs && !sleepers_at(*own.recent) && !sleepers_at(2.0 * *own.recent);
}

bool RailMeter::Impl::has_wide_ridge(std::span<const Rail> rails, const TrackSelection& selection, int side) {
  auto rail = [&](int k) -> const Rail& { return rails[static_cast<std::size_t>(selection.rails[static_cast<std::size_t>(k)])]; };
  const int first = 2 * side;
  for (const int k : {first, first + 1})
    if (const auto ratio = head_widths_.ratio(rail(k)); ratio && *ratio > options_.max_neighbour_width_ratio) return true;
  return false;
}

void RailMeter::Impl::describe(const cv::Mat& grey, std::span<const Rail> rails, const TrackSelection& selection,
                         int reference_side, const OwnSleepers& own, PairMeasurement& pair) {
  const std::optional<double> roll = roll_prior();
  pair.track_widths = roll ? track_widths(rails, selection, normalization_, alpha_, *roll) : std::nullopt;
  pair.distance_m = selection.distance.distance;
  pair.sigma_m = selection.distance.sigma;
  if (const auto thin = thin_heads_.sigma_m(rails, selection.rails, normalization_, alpha_, options_.selection.gauge_m))
    pair.sigma_m = std::hypot(pair.sigma_m, *thin);
  // The horizon's tilt: the camera's roll, else the one these four lines imply.
  const double tilt_deg = roll.value_or(selection.gauge_tilt_deg.value_or(0.0));
  const std::optional<SpacingChange> change =
      spacing_change(rails, selection.rails, normalization_, alpha_, options_.selection.gauge_m, tilt_deg);
  pair.spacing_change_m = change ? std::optional<double>(change->change_m) : std::nullopt;
  pair.spacing_change_sigma_m = change ? std::optional<double>(change->sigma_m) : std::nullopt;
  const double lines_sigma_m = pair.sigma_m, spread_m = change ? change->spread_m() : 0.0;
  pair.sigma_m = std::hypot(lines_sigma_m, spread_m);
  pair.flags = flags_of(grey, rails, selection, lines_sigma_m, spread_m, reference_side, own, pair.track_widths);
  pair.ok = pair.flags == 0;
  pair.q = selection.distance.q;
  pair.concurrency_deg = selection.concurrency_deg;
  pair.gauge_tilt_deg = selection.gauge_tilt_deg;
}

std::optional<double> RailMeter::Impl::roll_prior() const {
  if (options_.roll_deg) return options_.roll_deg;
  if (options_.track && roll_.size() >= options_.roll_prior_frames) return roll_.value();
  return std::nullopt;
}

std::optional<TrackSelection> RailMeter::Impl::pick(const cv::Mat& grey, std::vector<Rail>& candidates, Measurement& out) {
  out.rails.clear();
  out.other_rails.clear();
  out.pairs.clear();
  out.measured_pair = out.reference_track = -1;
  auto take = [&](TrackSelection selection) {
    for (const int index : selection.rails) out.rails.push_back(std::move(candidates[static_cast<std::size_t>(index)]));
    selection.rails = {0, 1, 2, 3};  // now the order of out.rails
    return selection;
  };
  if (!options_.rails.empty()) {
    // With hints: for each hint the nearest candidate, within the tolerance.
    std::array<int, 4> chosen{};
    for (int k = 0; k < 4; ++k) {
      double best = options_.hint_tolerance_px;
      chosen[k] = -1;
      for (std::size_t i = 0; i < candidates.size(); ++i) {
        const double gap = hint_gap_px(options_.rails[k], candidates[i], normalization_, alpha_);
        if (gap <= best && std::find(chosen.begin(), chosen.begin() + k, static_cast<int>(i)) == chosen.begin() + k) {
          best = gap;
          chosen[k] = static_cast<int>(i);
        }
      }
      if (chosen[k] < 0) return std::nullopt;
    }
    out.pairs.assign(1, PairMeasurement{});
    out.pairs[0].right_track = 1;
    out.measured_pair = 0;
    const TrackSelection selection = measure_tracks(candidates, chosen, normalization_, alpha_, options_.selection.gauge_m);
    describe(grey, candidates, selection, 0, OwnSleepers{}, out.pairs[0]);
    return take(selection);
  }

  LayoutPrior prior{roll_prior(), options_.roll_tolerance_deg, std::nullopt, options_.track_width_tolerance,
                    options_.track_width_ratio_tolerance};
  if (prior.roll_deg) prior.track_width = options_.track_width;
  const std::optional<TrackLayout> layout = find_tracks(candidates, normalization_, alpha_, options_.selection, prior);
  if (!layout) return std::nullopt;
  out.reference_track = layout->reference;
  // The camera's track is measured once, about the common vanishing point, for every pair.
  const std::array<int, 2> own = layout->tracks[static_cast<std::size_t>(layout->reference)].rails;
  const OwnSleepers sleepers = own_sleepers(grey, candidates[static_cast<std::size_t>(own[0])].line,
                                            candidates[static_cast<std::size_t>(own[1])].line, layout->vanishing_point);
  head_widths_.set_reference(candidates[static_cast<std::size_t>(own[0])], candidates[static_cast<std::size_t>(own[1])]);
  for (const TrackPair& pair : layout->pairs) {
    PairMeasurement& p = out.pairs.emplace_back();
    p.left_track = pair.left;
    p.right_track = pair.right;
    const int side = layout->reference == pair.left ? 0 : layout->reference == pair.right ? 1 : kNeitherSide;
    // find_tracks tested the lines as measured; the distance lets a poorly known rail give
    // way to the others (model::Collinear::most_likely), as on tracked frames.
    const TrackSelection measured =
        measure_tracks(candidates, pair.selection.rails, normalization_, alpha_, options_.selection.gauge_m);
    describe(grey, candidates, measured, side, sleepers, p);
    // A pair with the camera's track is measured on its rails' near parts, as measure()
    // measures the reported one (take_near_parts).
    if (side == kNeitherSide) continue;
    pair_rails_.clear();
    for (const int index : pair.selection.rails) pair_rails_.push_back(candidates[static_cast<std::size_t>(index)]);
    TrackSelection selection;
    measure_near_parts(grey, pair_rails_, side, pair_near_parts_, p, selection);
    head_widths_.set_reference(candidates[static_cast<std::size_t>(own[0])], candidates[static_cast<std::size_t>(own[1])]);
  }
  std::vector<bool> usable;
  for (const PairMeasurement& pair : out.pairs) usable.push_back(pair.ok);
  const TrackPair* chosen = layout->reference_pair(options_.pair, usable);
  if (!chosen) return std::nullopt;
  out.measured_pair = static_cast<int>(chosen - layout->pairs.data());
  for (int k = 0; k < static_cast<int>(layout->tracks.size()); ++k)
    if (k != chosen->left && k != chosen->right)
      for (const int index : layout->tracks[static_cast<std::size_t>(k)].rails)
        out.other_rails.push_back(candidates[static_cast<std::size_t>(index)]);
  return take(chosen->selection);
}

void RailMeter::Impl::assess(const std::optional<TrackSelection>& selection, Measurement& out) {
  out.ok = false;
  out.flags = kFewerThanFourRails;
  out.distance_m = out.sigma_m = out.q = out.concurrency_deg = 0.0;
  out.gauge_tilt_deg.reset();
  out.spacing_change_m.reset();
  out.spacing_change_sigma_m.reset();
  std::array<int, 4> at{0, 1, 2, 3};  // at[p]: the input rail now at position p
  if (selection) {
    // Into the order across the tracks, by swaps (a Rail moves without allocating).
    for (int k = 0; k < 4; ++k) {
      const int p = static_cast<int>(std::find(at.begin() + k, at.end(), selection->rails[k]) - at.begin());
      std::swap(out.rails[static_cast<std::size_t>(k)], out.rails[static_cast<std::size_t>(p)]);
      std::swap(at[k], at[p]);
    }
    // The measured pair's numbers, as described when it was picked (a distance only where q
    // gives one).
    const PairMeasurement& measured = out.pairs[static_cast<std::size_t>(out.measured_pair)];
    out.ok = measured.ok;
    out.flags = measured.flags;
    out.q = measured.q;
    out.concurrency_deg = measured.concurrency_deg;
    out.gauge_tilt_deg = measured.gauge_tilt_deg;
    out.spacing_change_m = measured.spacing_change_m;
    out.spacing_change_sigma_m = measured.spacing_change_sigma_m;
    if (selection->distance.ok()) {
      out.distance_m = measured.distance_m;
      out.sigma_m = measured.sigma_m;
    }
  }
  if (out.ok) {
    filter_.add(out.distance_m);
    if (out.gauge_tilt_deg) roll_.add(*out.gauge_tilt_deg);
    if (frame_sleeper_period_) sleeper_periods_.add(*frame_sleeper_period_);
    // A tracked rail keeps the support of its last full search (input rail at[k]).
    const std::array<Tracked, 4> previous = tracked_;
    // The bands follow the whole arcs, which reach as far as the rails.
    for (std::size_t k = 0; k < 4; ++k) {
      const Rail& rail = near_parts_taken_ ? followed_[static_cast<std::size_t>(at[k])] : out.rails[k];
      const auto [low, high] = arc_range(rail, normalization_, alpha_);
      const std::size_t support =
          out.tracked ? previous[static_cast<std::size_t>(at[k])].support : rail.points_px.size();
      tracked_[k] = {rail.line, low, high, support, rail.polarity};
    }
    const PairMeasurement& pair = out.pairs[static_cast<std::size_t>(out.measured_pair)];
    tracked_reference_ = out.reference_track == pair.right_track ? 1 : 0;
    locked_ = true;
    frames_without_distance_ = 0;
    if (!out.tracked) frames_without_sleepers_ = 0;
  }
  out.filtered_distance_m = filter_.value();
}

namespace {

// The median of the densest window [x, x + window(x)] of `values`; std::nullopt if empty.
template <typename Window>
std::optional<double> mode(std::vector<double> values, Window window) {
  if (values.empty()) return std::nullopt;
  std::sort(values.begin(), values.end());
  std::size_t best_first = 0, best_count = 0;
  for (std::size_t first = 0, last = 0; first < values.size(); ++first) {
    last = std::max(last, first);
    while (last < values.size() && values[last] <= values[first] + window(values[first])) ++last;
    if (last - first > best_count) {
      best_count = last - first;
      best_first = first;
    }
  }
  return values[best_first + best_count / 2];
}

// The roll inside the most of the intervals, the middle of the first stretch where they
// overlap most; std::nullopt if there are none.
std::optional<double> densest_roll(const std::vector<TrackLayout::Roll>& rolls) {
  if (rolls.empty()) return std::nullopt;
  std::vector<std::pair<double, int>> ends;  // (roll, +1 opening / -1 closing), openings first at a tie
  for (const TrackLayout::Roll& roll : rolls) {
    ends.emplace_back(roll.deg - roll.half_width_deg, 1);
    ends.emplace_back(roll.deg + roll.half_width_deg, -1);
  }
  std::sort(ends.begin(), ends.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first < b.first : a.second > b.second;
  });
  int inside = 0, most = 0;
  double best = 0.0;
  for (std::size_t i = 0; i < ends.size(); ++i) {
    inside += ends[i].second;
    if (inside > most && i + 1 < ends.size()) {
      most = inside;
      best = 0.5 * (ends[i].first + ends[i + 1].first);
    }
  }
  return best;
}

}  // namespace

LearntLayout learn_layout(std::span<const cv::Mat> frames, const model::Normalization& normalization, double alpha,
                          RailMeterOptions options) {
  options.track = false;
  options.roll_deg.reset();
  options.track_width.reset();
  RailMeter meter(normalization, alpha, options);
  const SelectionOptions& selection = options.selection;
  std::vector<std::vector<Rail>> lines;
  for (const cv::Mat& frame : frames) lines.push_back(meter.lines(frame));
  LearntLayout learnt;
  // Each pass: the values every frame's layout offers, once at least three frames show two
  // tracks; `seen` is shown each frame's layout too.
  auto gather = [&]<typename T>(const LayoutPrior& prior, const std::vector<T> TrackLayout::*offered, auto&& seen) {
    std::vector<T> values;
    std::size_t frames_with_tracks = 0;
    for (std::size_t i = 0; i < frames.size(); ++i)
      if (const auto layout = find_tracks(lines[i], normalization, alpha, selection, prior)) {
        values.insert(values.end(), ((*layout).*offered).begin(), ((*layout).*offered).end());
        ++frames_with_tracks;
        seen(i, *layout);
      }
    if (frames_with_tracks < 3) values.clear();
    return values;
  };
  LayoutPrior prior;
  prior.width_tolerance = options.track_width_tolerance;
  learnt.roll_deg = densest_roll(gather(prior, &TrackLayout::reference_rolls, [](std::size_t, const TrackLayout&) {}));
  if (!learnt.roll_deg) return learnt;
  prior.roll_deg = learnt.roll_deg;
  prior.roll_tolerance_deg = options.roll_tolerance_deg;
  // With the roll, the camera track's width and, from the same layouts, its sleeper period.
  SleeperProbe probe(normalization, alpha, options.sleepers);
  std::vector<double> periods;
  const auto sleepers = [&](std::size_t i, const TrackLayout& layout) {
    const std::array<int, 2> own = layout.tracks[static_cast<std::size_t>(layout.reference)].rails;
    if (!probe.measure(frames[i], lines[i][static_cast<std::size_t>(own[0])].line,
                       lines[i][static_cast<std::size_t>(own[1])].line, layout.vanishing_point, *learnt.roll_deg))
      return;
    if (const std::optional<double> period = probe.repeat_u()) periods.push_back(*period);
  };
  learnt.track_width = mode(gather(prior, &TrackLayout::reference_widths, sleepers),
                            [&](double width) { return 2.0 * options.track_width_tolerance * width; });
  if (periods.size() >= kMinSleeperPeriods) learnt.sleeper_period_u = upper_median(periods);
  return learnt;
}

std::pair<double, double> scene_range(const Rail& rail, const model::Vec2& direction,
                                      const model::Normalization& normalization, double alpha) {
  double low = std::numeric_limits<double>::infinity(), high = -low;
  for (const model::Vec2& p : rail.points_px) {
    const model::Vec3 xi = model::undistort_homogeneous(normalization.to_normalized(p), alpha);
    const double t = direction.dot(xi.head<2>() / xi.z());
    low = std::min(low, t);
    high = std::max(high, t);
  }
  return {low, high};
}

std::pair<double, double> arc_range(const Rail& rail, const model::Normalization& normalization, double alpha) {
  const model::Vec3& l = rail.line;
  return scene_range(rail, model::Vec2(-l.y(), l.x()) / l.head<2>().norm(), normalization, alpha);
}

void arc_polyline(const model::Vec3& l, double low, double high, const model::Normalization& normalization,
                  double alpha, double extend, int samples, std::vector<cv::Point>& polyline) {
  polyline.clear();
  if (!(high > low)) return;
  const double scale = l.head<2>().norm();
  const model::Vec2 normal = l.head<2>() / scale;
  const model::Vec2 foot = -l.z() / scale * normal;
  const model::Vec2 along(-normal.y(), normal.x());
  const double margin = extend * (high - low);
  const model::DivisionModel lens(alpha);
  for (int i = 0; i < samples; ++i) {
    const double t = low - margin + (high - low + 2.0 * margin) * i / (samples - 1);
    const auto x = lens.distort(foot + t * along);  // Eq. 6
    if (!x) continue;
    const model::Vec2 pixel = normalization.to_pixel(*x);
    polyline.emplace_back(static_cast<int>(std::lround(pixel.x())), static_cast<int>(std::lround(pixel.y())));
  }
}

std::vector<cv::Point> arc_polyline(const Rail& rail, const model::Normalization& normalization, double alpha,
                                    double extend, int samples) {
  const auto [low, high] = arc_range(rail, normalization, alpha);
  std::vector<cv::Point> polyline;
  arc_polyline(rail.line, low, high, normalization, alpha, extend, samples, polyline);
  return polyline;
}

}  // namespace divcam::rails
