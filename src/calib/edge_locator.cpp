#include "divcam/calib/edge_locator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "divcam/core/error.hpp"

namespace divcam::calib {
namespace {

constexpr double kStep = 0.25;          // px between profile samples
constexpr double kMaxReach = 16.0;      // px: no profile reaches further on either side
constexpr double kWindowSigmas = 3.0;   // the centroid window's half width in edge widths
constexpr double kWindowExtra = 0.5;    // px added to it (the pixel aperture's own spread)
constexpr double kMinWindow = 1.0;      // px: a narrower window cannot hold an edge
// The window ends this many edge widths before a neighbouring transition: the neighbour's
// derivative, of the other sign, would otherwise cancel the edge's own tail on that side
// and pull the centroid away from it (0.15-0.3 px for a standard tag's 1-cell border
// against a white data cell at a blur of a third of a cell).
constexpr double kNeighbourSigmas = 2.5;
constexpr int kPeakSmoothing = 4;       // samples each side (1 px) for finding the peak
constexpr int kMaxIterations = 30;

double bilinear(const cv::Mat& grey, double u, double v) {
  const int u0 = static_cast<int>(u);
  const int v0 = static_cast<int>(v);
  const double fu = u - u0;
  const double fv = v - v0;
  const std::uint8_t* r0 = grey.ptr<std::uint8_t>(v0);
  const std::uint8_t* r1 = grey.ptr<std::uint8_t>(std::min(v0 + 1, grey.rows - 1));
  const int u1 = std::min(u0 + 1, grey.cols - 1);
  return (1 - fv) * ((1 - fu) * r0[u0] + fu * r0[u1]) + fv * ((1 - fu) * r1[u0] + fu * r1[u1]);
}

// A profile along the normal: samples at s = i * kStep for i in [first, last] (i may be
// negative), and the derivative's positive part at the inner samples.
struct Profile {
  int first = 0;
  std::vector<double> value;
  std::vector<double> rise;  // max(0, d value / ds), grey levels per px; 0 at both ends

  int last() const { return first + static_cast<int>(value.size()) - 1; }
  double s(std::size_t k) const { return (first + static_cast<int>(k)) * kStep; }
  double value_at(double position) const {
    const double k = std::clamp(position / kStep - first, 0.0, static_cast<double>(value.size() - 1));
    const auto k0 = static_cast<std::size_t>(k);
    const std::size_t k1 = std::min(k0 + 1, value.size() - 1);
    return value[k0] + (k - static_cast<double>(k0)) * (value[k1] - value[k0]);
  }
};

// The centroid and the second moment of the rise inside [c - w, c + w], with the window's
// ends weighted by how much of a sample's quarter pixel they cover, so that the result
// moves continuously with c and w.
struct Moments {
  double mass = 0.0;
  double center = 0.0;
  double sigma = 0.0;
};

// The sigma of a Gaussian whose second moment inside +-w is `measured`: a window closer
// than 3 sigma cuts the tails, and a width taken at face value would shrink the next
// round's windows and margins further.
double untruncated_sigma(double measured, double w) {
  double sigma = measured;
  for (int i = 0; i < 20; ++i) {
    const double k = w / sigma;
    if (k > 6.0) break;
    const double phi = std::exp(-0.5 * k * k) / std::sqrt(2.0 * std::numbers::pi);
    const double kept = 1.0 - 2.0 * k * phi / std::erf(k / std::numbers::sqrt2);
    if (!(kept > 0.05)) break;  // too little of the edge inside to tell
    sigma = measured / std::sqrt(kept);
  }
  return sigma;
}

Moments moments(const Profile& p, double c, double w) {
  double mass = 0.0;
  double first = 0.0;
  double second = 0.0;
  const auto index = [&](double s) {
    return static_cast<std::size_t>(std::clamp(s / kStep - p.first, 0.0, static_cast<double>(p.rise.size())));
  };
  for (std::size_t k = index(c - w - kStep); k < index(c + w + 2.0 * kStep); ++k) {
    const double d = std::abs(p.s(k) - c);
    const double weight = std::clamp((w - d) / kStep + 0.5, 0.0, 1.0) * p.rise[k];
    mass += weight;
    first += weight * p.s(k);
    second += weight * p.s(k) * p.s(k);
  }
  if (!(mass > 0.0)) return {};
  const double center = first / mass;
  return {mass, center, std::sqrt(std::max(0.0, second / mass - center * center))};
}

}  // namespace

std::optional<EdgePoint> locate_edge(const cv::Mat& grey, const EdgeSearch& search, double min_contrast) {
  if (grey.type() != CV_8UC1) throw Error("edge location needs an 8-bit grey image");
  // The reaches count from the edge, which lies within the uncertainty of the seed.
  const double reach_dark = std::min(search.reach_dark, kMaxReach);
  const double reach_light = std::min(search.reach_light, kMaxReach);
  const int first = -static_cast<int>(std::floor((reach_dark + search.uncertainty) / kStep));
  const int last = static_cast<int>(std::floor((reach_light + search.uncertainty) / kStep));
  if (last - first < 8) return std::nullopt;
  const auto inside = [&](const model::Vec2& q) {
    return q.x() >= 0.0 && q.y() >= 0.0 && q.x() <= grey.cols - 1.0 && q.y() <= grey.rows - 1.0;
  };
  if (!inside(search.seed + first * kStep * search.normal) || !inside(search.seed + last * kStep * search.normal))
    return std::nullopt;

  thread_local Profile profile;
  profile.first = first;
  profile.value.resize(static_cast<std::size_t>(last - first + 1));
  profile.rise.assign(profile.value.size(), 0.0);
  for (std::size_t k = 0; k < profile.value.size(); ++k) {
    const model::Vec2 q = search.seed + profile.s(k) * search.normal;
    profile.value[k] = bilinear(grey, q.x(), q.y());
  }
  for (std::size_t k = 1; k + 1 < profile.value.size(); ++k)
    profile.rise[k] = std::max(0.0, (profile.value[k + 1] - profile.value[k - 1]) / (2.0 * kStep));

  // The strongest rise (smoothed over a pixel against noise) within the uncertainty.
  const double lo = profile.first * kStep;
  const double hi = profile.last() * kStep;
  int peak = -1;
  double best = 0.0;
  for (std::size_t k = kPeakSmoothing; k + kPeakSmoothing < profile.rise.size(); ++k) {
    if (std::abs(profile.s(k)) > search.uncertainty) continue;
    double sum = 0.0;
    for (std::size_t j = k - kPeakSmoothing; j <= k + kPeakSmoothing; ++j) sum += profile.rise[j];
    if (sum > best) {
      best = sum;
      peak = static_cast<int>(k);
    }
  }
  if (peak < 0) return std::nullopt;

  // The rise's own extent about the peak seeds the width when it is not given.
  double c = profile.s(static_cast<std::size_t>(peak));
  double sigma = search.width;
  if (!(sigma > 0.0)) {
    const double top = profile.rise[static_cast<std::size_t>(peak)];
    std::size_t a = static_cast<std::size_t>(peak);
    std::size_t b = a;
    while (a > 1 && profile.rise[a - 1] > 0.1 * top) --a;
    while (b + 2 < profile.rise.size() && profile.rise[b + 1] > 0.1 * top) ++b;
    sigma = std::max(0.25, 0.25 * (profile.s(b) - profile.s(a)));
  }
  double w = 0.0;
  Moments m;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    w = std::min({kWindowSigmas * sigma + kWindowExtra, reach_dark - kNeighbourSigmas * sigma,
                  reach_light - kNeighbourSigmas * sigma, c - lo - kStep, hi - kStep - c});
    if (w < kMinWindow) return std::nullopt;
    m = moments(profile, c, w);
    if (!(m.mass > 0.0)) return std::nullopt;
    const double moved = std::abs(m.center - c);
    const double widened = search.width > 0.0 ? 0.0 : std::abs(m.sigma - sigma);
    c = m.center;
    if (!(search.width > 0.0)) sigma = std::max(0.25, untruncated_sigma(m.sigma, w));
    if (moved < 1e-5 && widened < 1e-4) break;
  }
  if (std::abs(c) > search.uncertainty + kStep) return std::nullopt;  // drifted to another edge
  const double contrast = profile.value_at(c + w) - profile.value_at(c - w);
  if (contrast < min_contrast) return std::nullopt;
  return EdgePoint{search.seed + c * search.normal, untruncated_sigma(m.sigma, w), contrast};
}

}  // namespace divcam::calib
