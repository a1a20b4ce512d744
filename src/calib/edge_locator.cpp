#include "divcam/calib/edge_locator.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "divcam/core/error.hpp"

namespace divcam::calib {
namespace {

constexpr double kStep = 0.25;            // px between profile samples
constexpr double kSupportFraction = 0.1;  // of the peak: where the edge's derivative ends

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

}  // namespace

std::optional<model::Vec2> locate_edge(const cv::Mat& grey, const EdgeSearch& search,
                                       double min_contrast) {
  if (grey.type() != CV_8UC1) throw Error("edge location needs an 8-bit grey image");
  const int half = static_cast<int>(std::ceil(search.half_width / kStep));
  const int count = 2 * half + 1;
  if (half < 2) return std::nullopt;
  const model::Vec2 first = search.seed - half * kStep * search.normal;
  const model::Vec2 last = search.seed + half * kStep * search.normal;
  const auto inside = [&](const model::Vec2& p) {
    return p.x() >= 0.0 && p.y() >= 0.0 && p.x() <= grey.cols - 1.0 && p.y() <= grey.rows - 1.0;
  };
  if (!inside(first) || !inside(last)) return std::nullopt;

  thread_local std::vector<double> profile;
  profile.resize(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    const model::Vec2 p = first + i * kStep * search.normal;
    profile[static_cast<std::size_t>(i)] = bilinear(grey, p.x(), p.y());
  }
  if (profile.back() - profile.front() < min_contrast) return std::nullopt;

  // Central differences; the edge is the strongest rising (dark to light) peak.
  const auto derivative = [&](int i) {
    return profile[static_cast<std::size_t>(i + 1)] - profile[static_cast<std::size_t>(i - 1)];
  };
  int peak = 1;
  for (int i = 2; i < count - 1; ++i) {
    if (derivative(i) > derivative(peak)) peak = i;
  }
  const double top = derivative(peak);
  if (top <= 0.0) return std::nullopt;
  int from = peak;
  int to = peak;
  while (from > 1 && derivative(from - 1) > kSupportFraction * top) --from;
  while (to < count - 2 && derivative(to + 1) > kSupportFraction * top) ++to;
  if (from == 1 || to == count - 2) return std::nullopt;  // support cut by the search end

  double mass = 0.0;
  double moment = 0.0;
  for (int i = from; i <= to; ++i) {
    const double d = derivative(i);
    mass += d;
    moment += d * i;
  }
  const double offset = (moment / mass - half) * kStep;
  return search.seed + offset * search.normal;
}

}  // namespace divcam::calib
