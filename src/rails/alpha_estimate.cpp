#include "divcam/rails/alpha_estimate.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "divcam/core/error.hpp"
#include "moment_fit.hpp"
#include "track_selection.hpp"

namespace divcam::rails {
namespace {

using Points = std::vector<model::Vec2>;  // one line's points, normalised (Eq. 1)

// The lines the search finds at `alpha`, long enough to carry a bend.
std::vector<Points> find_lines(const cv::Mat& grey, const model::Normalization& normalization, double alpha,
                               const AlphaEstimateOptions& options) {
  // Of both kinds of ridges only the bright ones: a cab view's dark thin lines are mostly
  // overhead wires against the sky, and those sag.
  RailMeterOptions meter_options = options.meter;
  if (meter_options.ridges.polarity == Polarity::either) meter_options.ridges.polarity = Polarity::bright;
  RailMeter meter(normalization, alpha, meter_options);
  std::vector<Points> lines;
  for (const Rail& rail : meter.straight_lines(grey)) {
    if (rail.extent_px < options.min_extent_px) continue;
    Points& x = lines.emplace_back();
    for (const model::Vec2& p : rail.points_px) x.push_back(normalization.to_normalized(p));
  }
  return lines;
}

// C_k(alpha) = n_k rms^2 of the best arc of Eq. 29; infinite where none is real.
double cost(const Points& x, double alpha) {
  const auto fit = fit_arc_moments(x, alpha);
  return fit ? fit->rms * fit->rms * static_cast<double>(x.size()) : std::numeric_limits<double>::infinity();
}

struct LineAlpha {
  double alpha, variance;
  std::size_t points;
  double cost;
};

// Step 1 for one line: a scan at 0.01, golden section in the best cell, C'' by central
// differences.
std::optional<LineAlpha> line_alpha(const Points& x, double low, double high) {
  double best = low, best_cost = std::numeric_limits<double>::infinity();
  for (double a = low; a <= high; a += 0.01) {
    const double c = cost(x, a);
    if (c < best_cost) {
      best_cost = c;
      best = a;
    }
  }
  if (!std::isfinite(best_cost)) return std::nullopt;
  const double ratio = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = std::max(low, best - 0.01), b = std::min(high, best + 0.01);
  double c = b - ratio * (b - a), d = a + ratio * (b - a);
  double fc = cost(x, c), fd = cost(x, d);
  while (b - a > 1e-7) {
    if (fc < fd) {
      b = d, d = c, fd = fc, c = b - ratio * (b - a), fc = cost(x, c);
    } else {
      a = c, c = d, fc = fd, d = a + ratio * (b - a), fd = cost(x, d);
    }
  }
  const double alpha = 0.5 * (a + b), h = 0.01;
  const double c0 = cost(x, alpha);
  const double curvature = (cost(x, alpha + h) - 2.0 * c0 + cost(x, alpha - h)) / (h * h);
  if (!(curvature > 0.0) || !std::isfinite(curvature) || x.size() < 4) return std::nullopt;
  const double s2 = c0 / static_cast<double>(x.size() - 3);
  return LineAlpha{alpha, 2.0 * s2 / curvature, x.size(), c0};
}

struct Combined {
  double alpha, sigma;
  std::vector<LineAlpha> kept;
};

// Step 2, as a random-effects mean (DerSimonian and Laird): the lines scatter by their
// own variance plus a common tau^2 for what one line gets wrong as a whole, estimated
// from how much more they scatter than their variances say.
std::optional<Combined> combine(std::vector<LineAlpha> lines, int min_lines) {
  for (;;) {
    if (static_cast<int>(lines.size()) < min_lines) return std::nullopt;
    double sum_w = 0.0, sum_w2 = 0.0, sum_wa = 0.0;
    for (const LineAlpha& l : lines) {
      const double w = 1.0 / l.variance;
      sum_w += w;
      sum_w2 += w * w;
      sum_wa += w * l.alpha;
    }
    double q = 0.0;
    for (const LineAlpha& l : lines) q += (l.alpha - sum_wa / sum_w) * (l.alpha - sum_wa / sum_w) / l.variance;
    const double tau2 = std::max(0.0, (q - static_cast<double>(lines.size() - 1)) / (sum_w - sum_w2 / sum_w));
    double total_w = 0.0, mean = 0.0;
    for (const LineAlpha& l : lines) {
      total_w += 1.0 / (l.variance + tau2);
      mean += l.alpha / (l.variance + tau2);
    }
    mean /= total_w;
    double worst = 0.0;
    std::size_t worst_index = 0;
    for (std::size_t k = 0; k < lines.size(); ++k) {
      const double z2 = (lines[k].alpha - mean) * (lines[k].alpha - mean) / (lines[k].variance + tau2);
      if (z2 > worst) {
        worst = z2;
        worst_index = k;
      }
    }
    if (worst > 9.0 && static_cast<int>(lines.size()) > min_lines) {
      lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(worst_index));
      continue;
    }
    return Combined{mean, 1.0 / std::sqrt(total_w), std::move(lines)};
  }
}

}  // namespace

AlphaEstimate estimate_alpha(const cv::Mat& grey, const model::Normalization& normalization,
                             const AlphaEstimateOptions& options) {
  if (!(options.max_alpha > options.min_alpha) || options.min_lines < 2 || options.max_rounds < 1)
    throw Error("alpha estimation options out of range: max_alpha > min_alpha, min_lines >= 2, max_rounds >= 1");
  // The corners must stay inside C_alpha (Sec. 4.7): 1 + alpha r^2 > 0 with margin.
  const double corner2 = normalization.to_normalized({-0.5, -0.5}).squaredNorm();
  const double low = std::max(options.min_alpha, -0.9 / corner2), high = options.max_alpha;
  if (!(high > low)) throw Error("alpha estimation: the range left inside C_alpha is empty");

  AlphaEstimate estimate;
  estimate.alpha = std::clamp(0.0, low, high);
  std::optional<Combined> combined;
  for (int round = 0; round < options.max_rounds; ++round) {
    std::vector<LineAlpha> per_line;
    for (const Points& x : find_lines(grey, normalization, estimate.alpha, options))
      if (auto l = line_alpha(x, low, high)) per_line.push_back(*l);
    const std::size_t found = per_line.size();
    combined = combine(std::move(per_line), options.min_lines);
    if (!combined)
      throw Error("alpha estimation found " + std::to_string(found) + " usable straight lines of at least " +
                  std::to_string(static_cast<int>(options.min_extent_px)) + " px, needs " +
                  std::to_string(options.min_lines));
    const double change = std::abs(combined->alpha - estimate.alpha);
    estimate.alpha = std::clamp(combined->alpha, low, high);
    estimate.rounds = round + 1;
    if (change < 1e-4) break;
  }
  estimate.sigma = combined->sigma;
  estimate.lines = static_cast<int>(combined->kept.size());
  double squares = 0.0;
  for (const LineAlpha& l : combined->kept) {
    estimate.points += l.points;
    squares += l.cost;
  }
  estimate.rms_px = std::sqrt(squares / static_cast<double>(estimate.points)) * normalization.pixels_per_unit();
  return estimate;
}

AlphaEstimate estimate_alpha(std::span<const cv::Mat> frames, const model::Normalization& normalization,
                             const AlphaEstimateOptions& options) {
  std::vector<AlphaEstimate> each;
  std::string last_error;
  for (const cv::Mat& frame : frames) {
    try {
      each.push_back(estimate_alpha(frame, normalization, options));
    } catch (const Error& e) {
      last_error = e.what();
    }
  }
  if (each.empty())
    throw Error("alpha estimation: none of the " + std::to_string(frames.size()) + " frames has enough straight lines" +
                (last_error.empty() ? std::string() : " (" + last_error + ")"));
  if (each.size() == 1) return each.front();
  std::vector<LineAlpha> per_frame;
  for (const AlphaEstimate& e : each) per_frame.push_back({e.alpha, e.sigma * e.sigma, e.points, 0.0});
  const std::optional<Combined> combined = combine(std::move(per_frame), 2);
  AlphaEstimate estimate;
  estimate.alpha = combined->alpha;
  estimate.sigma = combined->sigma;
  estimate.frames = static_cast<int>(combined->kept.size());
  double squares = 0.0;
  for (const AlphaEstimate& e : each) {
    if (std::none_of(combined->kept.begin(), combined->kept.end(),
                     [&](const LineAlpha& kept) { return kept.alpha == e.alpha && kept.points == e.points; }))
      continue;
    estimate.rounds = std::max(estimate.rounds, e.rounds);
    estimate.lines += e.lines;
    estimate.points += e.points;
    squares += e.rms_px * e.rms_px * static_cast<double>(e.points);
  }
  estimate.rms_px = std::sqrt(squares / static_cast<double>(estimate.points));
  return estimate;
}

std::optional<double> distance_sigma_from_alpha(const Measurement& m, const model::Normalization& normalization,
                                                double alpha, double alpha_sigma, double gauge_m) {
  if (!m.ok || m.rails.size() != 4) return std::nullopt;
  std::array<double, 2> distances{};
  for (int side = 0; side < 2; ++side) {
    const double shifted = alpha + (side == 0 ? -alpha_sigma : alpha_sigma);
    std::vector<Rail> rails = m.rails;
    for (Rail& rail : rails) {
      Points x;
      for (const model::Vec2& p : rail.points_px) x.push_back(normalization.to_normalized(p));
      const auto fit = fit_arc_moments(x, shifted);
      if (!fit) return std::nullopt;
      rail.line = fit->line;
      rail.line_covariance = fit->line_covariance;
    }
    const TrackSelection t = measure_tracks(rails, {0, 1, 2, 3}, normalization, shifted, gauge_m);
    if (!t.distance.ok()) return std::nullopt;
    distances[side] = t.distance.distance;
  }
  return 0.5 * std::abs(distances[1] - distances[0]);
}

}  // namespace divcam::rails
