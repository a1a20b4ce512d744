// The undistortion LUT: for every output pixel, the source position it samples.
//
// Built once per (lens, source size, output geometry): output pixel -> undistorted xi
// (output_geometry.hpp) -> distorted x by the model's closed-form inverse (Eq. 6, or
// Eq. 35 for the iterated model) -> source pixel (Eq. 1 solved for the pixel).
//
// Positions are fixed point with kFractionBits = 8 fractional bits (1/256 px; OpenCV's
// CV_16SC2 maps have 1/32): the position error of 1/512 px keeps bilinear results within
// 1.2 levels of the exact value even on noise, where gradients reach 255 levels/px.
//
// Eq. 1 is symmetric about the distortion center: output pixels mirrored about the center
// sample source positions mirrored about it, so only one quadrant is stored, 8 bytes per
// four output pixels = 2 bytes per pixel (a little more for a decentered model, whose
// larger quadrant is the one stored). For the mirror to be exact on both grids the output
// image's offset from the image center is the distortion center's rounded to half pixels
// (a shift of at most 1/4 px; output_frame.hpp) and the distortion center is taken to
// half a LUT quantum (1/512 px).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "divcam/model/normalization.hpp"
#include "divcam/remap/output_geometry.hpp"
#include "divcam/remap/radial_map.hpp"

namespace divcam::remap {

// A source position in pixels times 2^kFractionBits, OpenCV's pixel-center convention.
// Valid positions lie in [0, (W_src-1) 2^k] x [0, (H_src-1) 2^k]; every other value
// (out of the source, out of the model's domain) is invalid and its pixel gets the fill.
struct SourcePosition {
  std::int32_t x;
  std::int32_t y;
};

// One output row as the map stores it. The pixels on one side of `split` (left of it
// when `mirrored_first`, else from it on) are mirrored: pixel u takes the entry of pixel
// mirror_u - u with x -> mirror_x - x. The others take their own entry. entries[0]
// belongs to output pixel `base`. With flip_y every y mirrors too, y -> mirror_y - y. A
// full map has split = width, base = 0 and no flip.
struct StoredRow {
  const SourcePosition* entries;
  int width;
  int split;
  bool mirrored_first;
  int base;
  int mirror_u;
  bool flip_y;
  std::int32_t mirror_x;
  std::int32_t mirror_y;

  bool mirrored(int u) const { return mirrored_first ? u < split : u >= split; }
  // The source position of output pixel u.
  SourcePosition at(int u) const {
    const bool flip_x = mirrored(u);
    const SourcePosition e = entries[(flip_x ? mirror_u - u : u) - base];
    return {flip_x ? mirror_x - e.x : e.x, flip_y ? mirror_y - e.y : e.y};
  }
};

class UndistortMap {
 public:
  static constexpr int kFractionBits = 8;
  static constexpr std::int32_t kOne = 1 << kFractionBits;

  // Throws divcam::Error for a source smaller than 2x2, a bad output size or a policy
  // that cannot be met.
  UndistortMap(const model::Normalization& source, const RadialMap& lens,
               const OutputGeometry& geometry = {});
  template <class Model>
    requires RadialModel<Model> || RadialPointModel<Model>
  UndistortMap(const model::Normalization& source, const Model& lens,
               const OutputGeometry& geometry = {})
      : UndistortMap(source, radial_map_of(lens), geometry) {}

  int width() const { return width_; }  // output size
  int height() const { return height_; }
  int source_width() const { return source_width_; }
  int source_height() const { return source_height_; }
  double scale() const { return scale_; }  // the solved scale of output_geometry.hpp
  // The output pixel that shows the distortion center (xi = 0), about which the output
  // mirrors: the principal point of the undistorted image.
  model::Vec2 principal_point() const { return {mirror_u_ / 2.0, mirror_v_ / 2.0}; }
  bool symmetric() const { return lut_width_ < width_ || lut_height_ < height_; }  // mirrored storage

  // The largest valid fixed-point coordinates.
  std::int32_t max_x() const { return (source_width_ - 1) * kOne; }
  std::int32_t max_y() const { return (source_height_ - 1) * kOne; }
  bool valid(SourcePosition p) const {
    return static_cast<std::uint32_t>(p.x) <= static_cast<std::uint32_t>(max_x()) &&
           static_cast<std::uint32_t>(p.y) <= static_cast<std::uint32_t>(max_y());
  }

  // Output row v as stored (the stored row and its mirroring).
  StoredRow stored_row(int v) const;
  // The positions of output row v (width() entries). Points into the LUT for the full
  // map, or into `scratch` (width() entries), which receives the mirrored quadrant row.
  const SourcePosition* row(int v, SourcePosition* scratch) const;

  std::size_t lut_bytes() const { return lut_.size() * sizeof(SourcePosition); }
  double bytes_per_pixel() const {
    return static_cast<double>(lut_bytes()) / (static_cast<double>(width_) * height_);
  }

  // CV_8UC1, 255 where the output pixel has a valid source position, 0 elsewhere.
  cv::Mat validity_mask() const;

 private:
  int width_;
  int height_;
  int source_width_;
  int source_height_;
  double scale_;
  // The stored quadrant: columns [first_column_, + lut_width_), rows [first_row_, +
  // lut_height_); the others mirror about the center, u -> mirror_u_ - u and v ->
  // mirror_v_ - v, their positions about the distortion center (mirror_x_, mirror_y_).
  int first_column_, lut_width_, split_u_;
  int first_row_, lut_height_, split_v_;
  bool columns_mirrored_first_, rows_mirrored_first_;  // StoredRow::mirrored_first
  int mirror_u_, mirror_v_;
  std::int32_t mirror_x_, mirror_y_;
  std::vector<SourcePosition> lut_;
};

}  // namespace divcam::remap
