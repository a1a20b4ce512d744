// The undistortion LUT: for every output pixel, the source position it samples.
//
// Built once per (lens, source size, output geometry): output pixel -> undistorted xi
// (output_geometry.hpp) -> distorted x by the model's closed-form inverse (Eq. 6, or
// Eq. 35 for the iterated model) -> source pixel (Eq. 1 solved for the pixel).
//
// Positions are fixed point with kFractionBits = 8 fractional bits (1/256 px; OpenCV's
// CV_16SC2 maps have 1/32): the position error of 1/512 px keeps bilinear results within
// 1.2 levels of the exact value even on noise, where gradients reach 255 levels/px. With the distortion centre at the sensor centre (the paper's
// Eq. 1) the map is symmetric under u -> W-1-u and v -> H-1-v, and source positions
// mirror as x -> (W_src-1) - x: only the top-left quadrant is stored, 8 bytes per four
// output pixels = 2 bytes per pixel. A decentred model keeps the full map (8 bytes/px).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "divcam/model/normalization.hpp"
#include "divcam/remap/output_geometry.hpp"
#include "divcam/remap/radial_map.hpp"

namespace divcam::remap {

// A source position in pixels times 2^kFractionBits, OpenCV's pixel-centre convention.
// Valid positions lie in [0, (W_src-1) 2^k] x [0, (H_src-1) 2^k]; every other value
// (out of the source, out of the model's domain) is invalid and its pixel gets the fill.
struct SourcePosition {
  std::int32_t x;
  std::int32_t y;
};

// One output row as the map stores it: output pixels [0, split) take entries[u], pixels
// [split, width) take entries[width-1-u] mirrored in x; with flip_y every y mirrors too.
// A full map has split = width and no flip.
struct StoredRow {
  const SourcePosition* entries;
  int width;
  int split;
  bool flip_y;
  std::int32_t max_x;  // the mirror maps x -> max_x - x and y -> max_y - y
  std::int32_t max_y;

  // The source position of output pixel u.
  SourcePosition at(int u) const {
    const bool flip_x = u >= split;
    const SourcePosition e = entries[flip_x ? width - 1 - u : u];
    return {flip_x ? max_x - e.x : e.x, flip_y ? max_y - e.y : e.y};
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
  bool symmetric() const { return symmetric_; }  // quadrant storage

  // The largest valid fixed-point coordinates.
  std::int32_t max_x() const { return (source_width_ - 1) * kOne; }
  std::int32_t max_y() const { return (source_height_ - 1) * kOne; }
  bool valid(SourcePosition p) const {
    return static_cast<std::uint32_t>(p.x) <= static_cast<std::uint32_t>(max_x()) &&
           static_cast<std::uint32_t>(p.y) <= static_cast<std::uint32_t>(max_y());
  }

  // Output row v as stored (the quadrant row and its mirroring).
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
  bool symmetric_;
  int lut_width_;  // entries per stored row: ceil(width/2) for the quadrant, else width
  std::vector<SourcePosition> lut_;
};

}  // namespace divcam::remap
