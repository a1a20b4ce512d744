#include "divcam/remap/output_geometry.hpp"

#include <cmath>
#include <cstdlib>
#include <functional>
#include <vector>

#include "divcam/core/error.hpp"
#include "output_frame.hpp"

namespace divcam::remap {
namespace {

// Pixel-center positions along the border of a width x height image.
std::vector<model::Vec2> border_pixels(int width, int height) {
  std::vector<model::Vec2> points;
  for (int u = 0; u < width; ++u) {
    points.emplace_back(u, 0);
    points.emplace_back(u, height - 1);
  }
  for (int v = 1; v + 1 < height; ++v) {
    points.emplace_back(0, v);
    points.emplace_back(width - 1, v);
  }
  return points;
}

constexpr double kMinScale = 1e-3;
constexpr double kMaxScale = 1e3;

// The boundary scale of a predicate that holds on one side only: bisection in log space.
// `holds_below` says that the predicate holds for scales below the boundary (crop), else
// above it (fit).
double bisect_scale(const std::function<bool(double)>& holds, bool holds_below,
                    const char* policy) {
  double lo = kMinScale, hi = kMaxScale;
  if (holds(holds_below ? lo : hi) == false || holds(holds_below ? hi : lo) == true)
    throw Error(std::string("output policy ") + policy + ": no scale in [1e-3, 1e3] meets it");
  for (int i = 0; i < 48; ++i) {
    const double mid = std::sqrt(lo * hi);
    if (holds(mid) == holds_below) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return holds_below ? lo : hi;
}

}  // namespace

OutputGeometry parse_output_geometry(std::string_view text) {
  OutputGeometry g;
  if (text == "center") return g;
  if (text == "fit") {
    g.policy = Policy::fit;
    return g;
  }
  if (text == "crop") {
    g.policy = Policy::crop;
    return g;
  }
  if (text.starts_with("scale:")) {
    const std::string number(text.substr(6));
    char* end = nullptr;
    const double s = std::strtod(number.c_str(), &end);
    if (!number.empty() && end == number.c_str() + number.size() && std::isfinite(s) && s > 0) {
      g.policy = Policy::scale;
      g.scale = s;
      return g;
    }
  }
  throw Error("output policy must be center, fit, crop or scale:S with S > 0, got '" +
              std::string(text) + "'");
}

std::string to_string(const OutputGeometry& geometry) {
  switch (geometry.policy) {
    case Policy::center: return "center";
    case Policy::fit: return "fit";
    case Policy::crop: return "crop";
    case Policy::scale: return "scale:" + std::to_string(geometry.scale);
  }
  return "?";
}

double solve_scale(const model::Normalization& source, const RadialMap& lens,
                   const OutputGeometry& geometry) {
  const OutputFrame out(source, geometry, 1.0);
  switch (geometry.policy) {
    case Policy::center: return 1.0;
    case Policy::scale:
      if (!(geometry.scale > 0) || !std::isfinite(geometry.scale))
        throw Error("output scale must be positive and finite, got " + std::to_string(geometry.scale));
      return geometry.scale;
    case Policy::fit: {
      // Undistort every source border pixel (Eq. 3); the region they enclose must lie
      // inside the output's pixel-center rectangle.
      std::vector<model::Vec2> xi;
      for (const auto& p : border_pixels(source.width(), source.height())) {
        const model::Vec2 x = source.to_normalized(p);
        const auto f = lens.undistort_factor(x.squaredNorm());
        const auto back = f ? lens.distort_factor((x * *f).squaredNorm()) : std::nullopt;
        // Past the singular circle (Sec. 4.7) or the fold the pixel has no unique
        // undistorted position: check that Eq. 6 brings it back.
        if (!f || *f <= 0 || !back || std::abs(*f * *back - 1.0) > 1e-9)
          throw Error("output policy fit: source pixel (" + std::to_string(p.x()) + ", " +
                      std::to_string(p.y()) + ") has no undistorted position for this lens");
        xi.push_back(x * *f);
      }
      return bisect_scale(
          [&](double s) {
            const OutputFrame frame(source, geometry, s);
            for (const auto& q : xi)
              if (!frame.contains(q)) return false;
            return true;
          },
          false, "fit");
    }
    case Policy::crop: {
      // Every output border pixel must map inside the source (Eq. 6).
      const auto border = border_pixels(out.width(), out.height());
      return bisect_scale(
          [&](double s) {
            const OutputFrame frame(source, geometry, s);
            for (const auto& p : border) {
              const model::Vec2 xi = frame.to_undistorted(p);
              const auto f = lens.distort_factor(xi.squaredNorm());
              if (!f) return false;
              const model::Vec2 pixel = source.to_pixel(xi * *f);
              if (!(pixel.x() >= 0 && pixel.y() >= 0 && pixel.x() <= source.width() - 1 &&
                    pixel.y() <= source.height() - 1))
                return false;
            }
            return true;
          },
          true, "crop");
    }
  }
  return 1.0;
}

}  // namespace divcam::remap
