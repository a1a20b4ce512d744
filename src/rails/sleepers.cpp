#include "sleepers.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "divcam/core/error.hpp"
#include "divcam/model/division.hpp"
#include "horizon.hpp"
#include "vanishing_search.hpp"

namespace divcam::rails {
namespace {

constexpr int kStepsPerWidth = 40;  // u steps per track width (lateral units)
constexpr double kShortestPeriod = 0.15, kLongestPeriod = 1.1;  // in track widths
constexpr int kMaxSamples = 4096;
constexpr std::array<double, 5> kAcross{0.2, 0.35, 0.5, 0.65, 0.8};  // taps across the strip, clear of the rails

int shortest_lag() { return static_cast<int>(std::floor(kShortestPeriod * kStepsPerWidth)); }
int longest_lag() { return static_cast<int>(std::ceil(kLongestPeriod * kStepsPerWidth)); }

// Bilinear brightness at a pixel position inside the frame.
double sample(const cv::Mat& grey, const model::Vec2& px) {
  const int u = static_cast<int>(px.x()), v = static_cast<int>(px.y());
  const double fu = px.x() - u, fv = px.y() - v;
  const unsigned char* top = grey.ptr<unsigned char>(v);
  const unsigned char* bottom = grey.ptr<unsigned char>(v + 1);
  return (1 - fv) * ((1 - fu) * top[u] + fu * top[u + 1]) + fv * ((1 - fu) * bottom[u] + fu * bottom[u + 1]);
}

}  // namespace

SleeperProbe::SleeperProbe(const model::Normalization& normalization, double alpha, const SleeperOptions& options)
    : normalization_(normalization), alpha_(alpha), options_(options) {
  if (!(options.min_correlation > 0.0 && options.min_correlation < 1.0))
    throw Error("sleepers: min_correlation must lie in (0, 1)");
  if (!(options.min_width_px >= 2.0)) throw Error("sleepers: min_width_px must be at least 2");
  profile_.reserve(kMaxSamples);
  trend_.reserve(kMaxSamples + 1);
  correlation_.reserve(static_cast<std::size_t>(longest_lag()) + 2);
}

bool SleeperProbe::measure(const cv::Mat& grey, const model::Vec3& left, const model::Vec3& right,
                           const model::Vec3& vanishing, double roll_deg) {
  profile_.clear();
  correlation_.clear();
  if (!near_image(vanishing)) return false;
  const model::Vec2 apex = vanishing.head<2>() / vanishing.z();
  const Horizon turned = horizon(roll_deg);
  const model::Vec2 &level = turned.level, &down = turned.down;
  // The row s below the horizon: the line {p : (p - apex) . down = s}; where a rail crosses it.
  auto on_row = [&](const model::Vec3& rail, double s) -> std::optional<model::Vec2> {
    const model::Vec3 row(down.x(), down.y(), -(apex.dot(down) + s));
    const model::Vec3 p = rail.cross(row);
    if (std::abs(p.z()) < 1e-12) return std::nullopt;
    return model::Vec2(p.head<2>() / p.z());
  };
  const auto left_1 = on_row(left, 1.0), right_1 = on_row(right, 1.0);
  if (!left_1 || !right_1) return false;
  const double width = std::abs((*right_1 - *left_1).dot(level));  // lateral units: the row at s = 1
  if (!(width > 0.0)) return false;
  step_u_ = width / kStepsPerWidth;

  const model::DivisionModel lens(alpha_);
  bool inside = false;
  for (int step = 1; step <= 2 * kMaxSamples && static_cast<int>(profile_.size()) < kMaxSamples; ++step) {
    const double s = 1.0 / (step * step_u_);
    const auto a = on_row(left, s), b = on_row(right, s);
    if (!a || !b) break;
    const auto pa = lens.distort(*a), pb = lens.distort(*b);
    bool in_frame = pa && pb;
    // Where the track is narrower than this the sleepers blur into one another (and a
    // track that never enters the frame ends the loop here).
    if (in_frame && (normalization_.to_pixel(*pb) - normalization_.to_pixel(*pa)).norm() < options_.min_width_px) break;
    double sum = 0.0;
    for (std::size_t k = 0; in_frame && k < kAcross.size(); ++k) {
      const auto x = lens.distort(*a + kAcross[k] * (*b - *a));
      const model::Vec2 px = x ? normalization_.to_pixel(*x) : model::Vec2(-1.0, -1.0);
      in_frame = px.x() >= 0.0 && px.y() >= 0.0 && px.x() < grey.cols - 1 && px.y() < grey.rows - 1;
      if (in_frame) sum += sample(grey, px);
    }
    if (!in_frame) {
      if (inside) break;  // left the frame again
      continue;           // not yet in it: below or beside the frame
    }
    inside = true;
    profile_.push_back(sum / static_cast<double>(kAcross.size()));
  }
  const int n = static_cast<int>(profile_.size()), longest = longest_lag();
  if (n < 3 * longest) return false;

  // The slow trend (light, ballast colour, the strip's narrowing) is the mean over two of
  // the longest periods: what is left repeats at the sleepers.
  trend_.assign(1, 0.0);
  for (const double value : profile_) trend_.push_back(trend_.back() + value);
  std::vector<double>& detrended = profile_;
  for (int i = 0; i < n; ++i) {
    const int first = std::max(0, i - longest), end = std::min(n, i + longest + 1);
    detrended[static_cast<std::size_t>(i)] -= (trend_[static_cast<std::size_t>(end)] - trend_[static_cast<std::size_t>(first)]) / (end - first);
  }
  double variance = 0.0;
  for (const double value : detrended) variance += value * value;
  variance /= n;
  if (!(variance > 1e-6)) return true;  // flat: no repeat at any lag
  correlation_.assign(static_cast<std::size_t>(longest) + 2, 0.0);
  for (int lag = 1; lag <= longest + 1; ++lag) {
    double sum = 0.0;
    for (int i = 0; i + lag < n; ++i) sum += detrended[static_cast<std::size_t>(i)] * detrended[static_cast<std::size_t>(i + lag)];
    correlation_[static_cast<std::size_t>(lag)] = sum / ((n - lag) * variance);
  }
  return true;
}

std::optional<double> SleeperProbe::period_u() const {
  if (correlation_.empty()) return std::nullopt;
  int best = -1;
  for (int lag = shortest_lag(); lag <= longest_lag(); ++lag) {
    const double r = correlation_[static_cast<std::size_t>(lag)];
    const bool peak = r >= correlation_[static_cast<std::size_t>(lag - 1)] && r >= correlation_[static_cast<std::size_t>(lag + 1)];
    if (peak && (best < 0 || r > correlation_[static_cast<std::size_t>(best)])) best = lag;
  }
  if (best < 0) return std::nullopt;
  return best * step_u_;
}

std::optional<double> SleeperProbe::repeat_u() const {
  const std::optional<double> period = period_u();
  if (period && correlation_at(*period) >= options_.min_correlation) return period;
  return std::nullopt;
}

double SleeperProbe::correlation_at(double period_u) const {
  if (correlation_.empty() || !(step_u_ > 0.0)) return 0.0;
  const int center = static_cast<int>(std::lround(period_u / step_u_));
  double best = 0.0;
  for (int lag = std::max(1, center - 1); lag <= std::min(longest_lag() + 1, center + 1); ++lag)
    best = std::max(best, correlation_[static_cast<std::size_t>(lag)]);
  return best;
}

}  // namespace divcam::rails
