#include "divcam/rails/rail_meter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "divcam/core/error.hpp"
#include "divcam/model/circle.hpp"
#include "divcam/model/division.hpp"
#include "divcam/model/homogeneous.hpp"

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
  std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
  return gaps[gaps.size() / 2];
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

}  // namespace

std::vector<std::string> flag_names(std::uint32_t flags) {
  std::vector<std::string> names;
  if (flags & kFewerThanFourRails) names.emplace_back("fewer_than_four_rails");
  if (flags & kNotConcurrent) names.emplace_back("not_concurrent");
  if (flags & kNonPositiveQ) names.emplace_back("non_positive_q");
  if (flags & kSigmaTooLarge) names.emplace_back("sigma_too_large");
  if (flags & kOutOfRange) names.emplace_back("out_of_range");
  return names;
}

RailMeter::RailMeter(const model::Normalization& normalization, double alpha, const RailMeterOptions& options)
    : normalization_(normalization),
      alpha_(alpha),
      options_(options),
      ridges_(options.ridges),
      hough_(normalization_, alpha, options.hough),
      fitter_(normalization_, alpha, options.fit),
      tracker_(normalization_, alpha, widened(options.fit, options.track_band_px)),
      filter_(options.filter_window) {
  const int width = normalization.width(), height = normalization.height();
  if (width < 8 || height < 8)
    throw Error("rail measurement needs frames of at least 8x8 pixels, got " + std::to_string(width) + "x" +
                std::to_string(height));
  if (!std::isfinite(alpha)) throw Error("alpha must be a finite number");
  if (!(options.gauge_m > 0.0) || !std::isfinite(options.gauge_m))
    throw Error("the gauge must be a positive length, got " + std::to_string(options.gauge_m));
  if (!(options.min_distance_m > options.gauge_m) || !(options.max_distance_m > options.min_distance_m))
    throw Error("the plausible track distances must satisfy gauge < min_distance_m < max_distance_m");
  if (!options.rails.empty() && options.rails.size() != 4)
    throw Error("rail hints must name all four rails, got " + std::to_string(options.rails.size()));
  for (const RailHint& hint : options.rails)
    if (hint.points.empty()) throw Error("a rail hint needs at least one pixel position");
  if (!options.regions.empty()) {
    region_mask_ = cv::Mat::zeros(height, width, CV_8UC1);
    for (const cv::Rect& region : options.regions) {
      const cv::Rect clipped = region & cv::Rect(0, 0, width, height);
      if (clipped.empty()) throw Error("a search region lies outside the image");
      region_mask_(clipped).setTo(255);
    }
  }
}

void RailMeter::reset() {
  tracked_.clear();
  filter_.clear();
}

Measurement RailMeter::measure(const cv::Mat& grey) {
  if (grey.type() != CV_8UC1)
    throw Error("RailMeter::measure needs an 8-bit grey frame, got OpenCV type " + std::to_string(grey.type()));
  if (grey.cols != normalization_.width() || grey.rows != normalization_.height())
    throw Error("frame is " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) + ", the meter was set up for " +
                std::to_string(normalization_.width()) + "x" + std::to_string(normalization_.height()));
  if (options_.track && tracked_.size() == 4) {
    if (auto rails = follow(grey)) {
      TrackSelection selection = measure_tracks(*rails, {0, 1, 2, 3}, normalization_, alpha_, options_.gauge_m);
      Measurement measurement = assess(std::move(*rails), selection);
      if (measurement.ok) {
        measurement.tracked = true;
        return measurement;
      }
    }
  }
  std::vector<Rail> candidates = search(grey);
  const auto selection = pick(candidates);
  return assess(std::move(candidates), selection);
}

std::vector<Rail> RailMeter::search(const cv::Mat& grey) {
  ridges_.detect(grey, region_mask_, points_);
  const std::vector<model::Vec2> normalized = fitter_.normalize(points_);
  std::vector<Rail> found;
  for (const HoughPeak& peak : hough_.peaks(points_)) {
    auto rail = fitter_.refine(peak.line, points_, normalized);
    if (rail) found.push_back(std::move(*rail));
  }
  // Several peaks may refine to the same rail, and a grooved tram rail shows two bright
  // strips a few head widths apart: keep the best supported arc of each.
  std::sort(found.begin(), found.end(), [](const Rail& a, const Rail& b) { return a.points_px.size() > b.points_px.size(); });
  std::vector<Rail> distinct;
  for (Rail& rail : found) {
    const bool duplicate = std::any_of(distinct.begin(), distinct.end(), [&](const Rail& kept) {
      const double same_rail_px = std::max(2.0 * options_.fit.final_gate_px, 4.0 * std::max(rail.width_px, kept.width_px));
      return median_gap_px(rail, kept, normalization_, alpha_) < same_rail_px;
    });
    if (!duplicate) distinct.push_back(std::move(rail));
  }
  return distinct;
}

std::optional<std::vector<Rail>> RailMeter::follow(const cv::Mat& grey) {
  band_mask_ = cv::Mat::zeros(grey.size(), CV_8UC1);
  const int thickness = static_cast<int>(std::ceil(2.0 * options_.track_band_px)) + 1;
  for (const Rail& rail : tracked_)
    cv::polylines(band_mask_, arc_polyline(rail, normalization_, alpha_, 0.1), false, cv::Scalar(255), thickness);
  if (!region_mask_.empty()) cv::bitwise_and(band_mask_, region_mask_, band_mask_);
  ridges_.detect(grey, band_mask_, points_);
  const std::vector<model::Vec2> normalized = tracker_.normalize(points_);
  std::vector<Rail> rails;
  for (const Rail& previous : tracked_) {
    auto rail = tracker_.refine(previous.line, points_, normalized);
    if (!rail) return std::nullopt;
    rails.push_back(std::move(*rail));
  }
  return rails;
}

std::optional<TrackSelection> RailMeter::pick(const std::vector<Rail>& candidates) const {
  if (options_.rails.empty()) {
    SelectionOptions selection{options_.gauge_m, options_.min_distance_m, options_.max_distance_m,
                               options_.max_concurrency_deg, options_.ground_below_vanishing_point};
    return select_tracks(candidates, normalization_, alpha_, selection);
  }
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
  return measure_tracks(candidates, chosen, normalization_, alpha_, options_.gauge_m);
}

Measurement RailMeter::assess(std::vector<Rail> rails, std::optional<TrackSelection> selection) {
  Measurement m;
  if (!selection) {
    tracked_.clear();
    m.filtered_distance_m = filter_.value();
    return m;
  }
  m.flags = 0;
  for (const int index : selection->rails) m.rails.push_back(std::move(rails[static_cast<std::size_t>(index)]));
  const model::RailDistance& d = selection->distance;
  m.q = d.q;
  m.concurrency_deg = selection->concurrency_deg;
  if (!d.ok()) {
    m.flags |= kNonPositiveQ;
  } else {
    m.distance_m = d.distance;
    m.sigma_m = d.sigma;
    if (d.sigma > options_.max_sigma_m) m.flags |= kSigmaTooLarge;
    if (d.distance < options_.min_distance_m || d.distance > options_.max_distance_m) m.flags |= kOutOfRange;
  }
  if (selection->concurrency_deg > options_.max_concurrency_deg) m.flags |= kNotConcurrent;
  m.ok = m.flags == 0;
  if (m.ok) {
    filter_.add(m.distance_m);
    tracked_ = m.rails;
  } else {
    tracked_.clear();
  }
  m.filtered_distance_m = filter_.value();
  return m;
}

std::vector<cv::Point> arc_polyline(const Rail& rail, const model::Normalization& normalization, double alpha,
                                    double extend, int samples) {
  const model::Vec3& l = rail.line;
  const double scale = l.head<2>().norm();
  const model::Vec2 normal = l.head<2>() / scale;
  const model::Vec2 foot = -l.z() / scale * normal;
  const model::Vec2 along(-normal.y(), normal.x());
  double low = std::numeric_limits<double>::infinity(), high = -low;
  for (const model::Vec2& p : rail.points_px) {
    const model::Vec3 xi = model::undistort_homogeneous(normalization.to_normalized(p), alpha);
    const double t = along.dot(xi.head<2>() / xi.z());
    low = std::min(low, t);
    high = std::max(high, t);
  }
  std::vector<cv::Point> polyline;
  if (!(high > low)) return polyline;
  const double margin = extend * (high - low);
  const model::DivisionModel lens(alpha);
  for (int i = 0; i < samples; ++i) {
    const double t = low - margin + (high - low + 2.0 * margin) * i / (samples - 1);
    const auto x = lens.distort(foot + t * along);  // Eq. 6
    if (!x) continue;
    const model::Vec2 pixel = normalization.to_pixel(*x);
    polyline.emplace_back(static_cast<int>(std::lround(pixel.x())), static_cast<int>(std::lround(pixel.y())));
  }
  return polyline;
}

}  // namespace divcam::rails
