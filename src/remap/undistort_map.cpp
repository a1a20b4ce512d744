#include "divcam/remap/undistort_map.hpp"

#include <algorithm>
#include <cmath>

#include "divcam/core/error.hpp"
#include "factor_table.hpp"
#include "output_frame.hpp"

namespace divcam::remap {
namespace {

// Far outside every source, and still outside after mirroring (mirror - kInvalid); the
// AVX-512 split_step() (kernels_x86.cpp) relies on this value.
constexpr SourcePosition kInvalid{-(1 << 23), -(1 << 23)};

// Round half up of a value in (-0.5, 2^30): truncation of a positive number is its floor,
// and truncation is one instruction where std::lround is a library call.
std::int32_t round_positive(double value) { return static_cast<std::int32_t>(value + 0.5); }

}  // namespace

namespace {

// Which part of [0, size) a map stores when output pixel i mirrors to mirror - i: the
// part from the border the distortion center has moved away from up to the center. It is
// the longer one, so every other pixel's mirror is stored; and a stored position outside
// the source on that side mirrors to one outside on the other, so invalid stays invalid.
// `center_after_middle` tells the side from the source's center, which the output's
// rounded one may put on the middle. `split` is where stored and mirrored pixels meet.
struct StoredPart {
  int first;
  int count;
  int split;
  bool mirrored_first;
};

StoredPart stored_part(int mirror, int size, bool center_after_middle) {
  if (center_after_middle) {  // [0, split) is stored
    const int split = std::min(size, mirror / 2 + 1);
    return {0, split, split, false};
  }
  const int first = std::max(0, (mirror + 1) / 2);  // [first, size) is stored
  return {first, size - first, first, true};
}

// The distortion center offset to half a LUT quantum: the mirror constants are then whole.
model::Vec2 to_half_quantum(const model::Vec2& offset) {
  const double q = 2.0 * UndistortMap::kOne;
  return {std::round(offset.x() * q) / q, std::round(offset.y() * q) / q};
}

}  // namespace

UndistortMap::UndistortMap(const model::Normalization& given_source, const RadialMap& lens,
                           const OutputGeometry& geometry)
    : source_width_(given_source.width()), source_height_(given_source.height()) {
  if (source_width_ < 2 || source_height_ < 2)
    throw Error("the remap needs a source of at least 2x2 pixels, got " +
                std::to_string(source_width_) + "x" + std::to_string(source_height_));
  if (source_width_ > 16384 || source_height_ > 16384)
    throw Error("the remap handles sources up to 16384x16384, got " +
                std::to_string(source_width_) + "x" + std::to_string(source_height_));
  if (!lens.distort_factor || !lens.undistort_factor)
    throw Error("the remap needs a lens with both radial factors");
  const model::Normalization source(source_width_, source_height_, to_half_quantum(given_source.center_offset_px()));
  scale_ = solve_scale(source, lens, geometry);
  const OutputFrame out(source, geometry, scale_);
  width_ = out.width();
  height_ = out.height();
  mirror_u_ = out.mirror_u();
  mirror_v_ = out.mirror_v();
  const model::Vec2 offset = source.center_offset_px();
  mirror_x_ = max_x() + static_cast<std::int32_t>(std::lround(2 * kOne * offset.x()));
  mirror_y_ = max_y() + static_cast<std::int32_t>(std::lround(2 * kOne * offset.y()));
  const StoredPart columns = stored_part(mirror_u_, width_, mirror_x_ >= max_x()),
                   rows = stored_part(mirror_v_, height_, mirror_y_ >= max_y());
  first_column_ = columns.first;
  lut_width_ = columns.count;
  split_u_ = columns.split;
  columns_mirrored_first_ = columns.mirrored_first;
  first_row_ = rows.first;
  lut_height_ = rows.count;
  split_v_ = rows.split;
  rows_mirrored_first_ = rows.mirrored_first;
  lut_.resize(static_cast<std::size_t>(lut_width_) * lut_height_);

  // Per column and per row the undistorted coordinate; the inner loop is then one
  // radial factor (Eq. 6 / Eq. 35, from the table) and two multiply-adds.
  const double ppu = source.pixels_per_unit();
  const model::Vec2 center = source.to_pixel(model::Vec2::Zero());
  std::vector<double> xi_u(static_cast<std::size_t>(lut_width_)), xi_v(static_cast<std::size_t>(lut_height_));
  for (int i = 0; i < lut_width_; ++i) xi_u[i] = out.to_undistorted({first_column_ + i, 0}).x();
  for (int i = 0; i < lut_height_; ++i) xi_v[i] = out.to_undistorted({0, first_row_ + i}).y();
  const auto largest_square = [](const std::vector<double>& xi) {
    double m = 0;
    for (double x : xi) m = std::max(m, x * x);
    return m;
  };
  const double s_max = largest_square(xi_u) + largest_square(xi_v);
  // 1e-10 px: the table changes no rounding of a position to the LUT's quantum in practice.
  const FactorTable factor(lens, s_max, 1e-10 / (std::sqrt(s_max) * ppu + 1e-300));
  const double max_x_fixed = max_x(), max_y_fixed = max_y();
  for (int v = 0; v < lut_height_; ++v) {
    SourcePosition* row = lut_.data() + static_cast<std::size_t>(v) * lut_width_;
    for (int u = 0; u < lut_width_; ++u) {
      const double f = factor(xi_u[u] * xi_u[u] + xi_v[v] * xi_v[v]);
      row[u] = kInvalid;
      if (std::isnan(f)) continue;
      // Eq. 1 solved for the pixel, in fixed point.
      const double x = (center.x() + xi_u[u] * f * ppu) * kOne, y = (center.y() + xi_v[v] * f * ppu) * kOne;
      if (x > -0.5 && y > -0.5 && x < max_x_fixed + 0.5 && y < max_y_fixed + 0.5)
        row[u] = {round_positive(x), round_positive(y)};
    }
  }
}

StoredRow UndistortMap::stored_row(int v) const {
  // Eq. 1 is symmetric about the distortion center: row mirror_v - v mirrors row v, column
  // mirror_u - u column u, and a source position mirrors as x -> mirror_x - x.
  const bool flip_y = rows_mirrored_first_ ? v < split_v_ : v >= split_v_;
  const int stored = (flip_y ? mirror_v_ - v : v) - first_row_;
  return {lut_.data() + static_cast<std::size_t>(stored) * lut_width_,
          width_,
          split_u_,
          columns_mirrored_first_,
          first_column_,
          mirror_u_,
          flip_y,
          mirror_x_,
          mirror_y_};
}

const SourcePosition* UndistortMap::row(int v, SourcePosition* scratch) const {
  const StoredRow stored = stored_row(v);
  if (lut_width_ == width_ && !stored.flip_y) return stored.entries;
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
