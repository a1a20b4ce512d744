#include "divcam/remap/undistort_map.hpp"

#include <algorithm>
#include <cmath>

#include "divcam/core/error.hpp"
#include "factor_table.hpp"
#include "output_frame.hpp"

namespace divcam::remap {
namespace {

// Far outside every source, and still outside after mirroring (max - kInvalid).
constexpr SourcePosition kInvalid{-(1 << 28), -(1 << 28)};

// Round half up of a value in (-0.5, 2^30): truncation of a positive number is its floor,
// and truncation is one instruction where std::lround is a library call.
std::int32_t round_positive(double value) { return static_cast<std::int32_t>(value + 0.5); }

}  // namespace

UndistortMap::UndistortMap(const model::Normalization& source, const RadialMap& lens,
                           const OutputGeometry& geometry)
    : source_width_(source.width()), source_height_(source.height()) {
  if (source_width_ < 2 || source_height_ < 2)
    throw Error("the remap needs a source of at least 2x2 pixels, got " +
                std::to_string(source_width_) + "x" + std::to_string(source_height_));
  if (source_width_ > 16384 || source_height_ > 16384)
    throw Error("the remap handles sources up to 16384x16384, got " +
                std::to_string(source_width_) + "x" + std::to_string(source_height_));
  if (!lens.distort_factor || !lens.undistort_factor)
    throw Error("the remap needs a lens with both radial factors");
  scale_ = solve_scale(source, lens, geometry);
  const OutputFrame out(source, geometry, scale_);
  width_ = out.width();
  height_ = out.height();
  symmetric_ = source.center_offset_px().isZero(0.0);
  lut_width_ = symmetric_ ? (width_ + 1) / 2 : width_;
  const int lut_height = symmetric_ ? (height_ + 1) / 2 : height_;
  lut_.resize(static_cast<std::size_t>(lut_width_) * lut_height);

  // Per column and per row the undistorted coordinate; the inner loop is then one
  // radial factor (Eq. 6 / Eq. 35, from the table) and two multiply-adds.
  const double ppu = source.pixels_per_unit();
  const model::Vec2 centre = source.to_pixel(model::Vec2::Zero());
  std::vector<double> xi_u(static_cast<std::size_t>(lut_width_)), xi_v(static_cast<std::size_t>(lut_height));
  for (int u = 0; u < lut_width_; ++u) xi_u[u] = out.to_undistorted({u, 0}).x();
  for (int v = 0; v < lut_height; ++v) xi_v[v] = out.to_undistorted({0, v}).y();
  const auto largest_square = [](const std::vector<double>& xi) {
    double m = 0;
    for (double x : xi) m = std::max(m, x * x);
    return m;
  };
  const double s_max = largest_square(xi_u) + largest_square(xi_v);
  // 1e-10 px: the table changes no rounding of a position to the LUT's quantum in practice.
  const FactorTable factor(lens, s_max, 1e-10 / (std::sqrt(s_max) * ppu + 1e-300));
  const double max_x_fixed = max_x(), max_y_fixed = max_y();
  for (int v = 0; v < lut_height; ++v) {
    SourcePosition* row = lut_.data() + static_cast<std::size_t>(v) * lut_width_;
    for (int u = 0; u < lut_width_; ++u) {
      const double f = factor(xi_u[u] * xi_u[u] + xi_v[v] * xi_v[v]);
      row[u] = kInvalid;
      if (std::isnan(f)) continue;
      // Eq. 1 solved for the pixel, in fixed point.
      const double x = (centre.x() + xi_u[u] * f * ppu) * kOne, y = (centre.y() + xi_v[v] * f * ppu) * kOne;
      if (x > -0.5 && y > -0.5 && x < max_x_fixed + 0.5 && y < max_y_fixed + 0.5)
        row[u] = {round_positive(x), round_positive(y)};
    }
  }
}

StoredRow UndistortMap::stored_row(int v) const {
  if (!symmetric_) return {lut_.data() + static_cast<std::size_t>(v) * width_, width_, width_, false, max_x(), max_y()};
  // Eq. 1 is symmetric about the sensor centre: row H-1-v mirrors row v, column W-1-u
  // mirrors column u, and a source position mirrors as x -> max - x.
  const bool flip_y = v >= (height_ + 1) / 2;
  const SourcePosition* entries = lut_.data() + static_cast<std::size_t>(flip_y ? height_ - 1 - v : v) * lut_width_;
  return {entries, width_, lut_width_, flip_y, max_x(), max_y()};
}

const SourcePosition* UndistortMap::row(int v, SourcePosition* scratch) const {
  const StoredRow stored = stored_row(v);
  if (stored.split == width_ && !stored.flip_y) return stored.entries;
  for (int u = 0; u < width_; ++u) scratch[u] = stored.at(u);
  return scratch;
}

cv::Mat UndistortMap::validity_mask() const {
  cv::Mat mask(height_, width_, CV_8UC1);
  std::vector<SourcePosition> scratch(static_cast<std::size_t>(width_));
  for (int v = 0; v < height_; ++v) {
    const SourcePosition* p = row(v, scratch.data());
    auto* m = mask.ptr<std::uint8_t>(v);
    for (int u = 0; u < width_; ++u) m[u] = valid(p[u]) ? 255 : 0;
  }
  return mask;
}

}  // namespace divcam::remap
