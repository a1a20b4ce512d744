// Output pixel <-> undistorted point for a solved scale (the formula of
// output_geometry.hpp).
#pragma once

#include "divcam/core/error.hpp"
#include "divcam/model/normalization.hpp"
#include "divcam/remap/output_geometry.hpp"

namespace divcam::remap {

// The output image is centered on the distortion center, its offset from the image center
// rounded to half pixels (a shift of at most 1/4 px), so that twice the offset is whole
// and output pixels mirror onto output pixels about it (undistort_map.hpp).
class OutputFrame {
 public:
  OutputFrame(const model::Normalization& source, const OutputGeometry& geometry, double scale)
      : width_(geometry.width > 0 ? geometry.width : source.width()),
        height_(geometry.height > 0 ? geometry.height : source.height()),
        offset_((2 * source.center_offset_px()).array().round().matrix() / 2),
        factor_(scale / source.pixels_per_unit()) {
    if (geometry.width < 0 || geometry.height < 0 || width_ > 16384 || height_ > 16384)
      throw Error("output size must be between 1x1 and 16384x16384, got " +
                  std::to_string(geometry.width) + "x" + std::to_string(geometry.height));
  }

  int width() const { return width_; }
  int height() const { return height_; }
  // Output pixel u mirrors about the distortion center to mirror_u() - u (v likewise).
  int mirror_u() const { return static_cast<int>(2 * offset_.x()) + width_ - 1; }
  int mirror_v() const { return static_cast<int>(2 * offset_.y()) + height_ - 1; }

  model::Vec2 to_undistorted(const model::Vec2& pixel) const {
    return factor_ * (pixel - offset_ - 0.5 * model::Vec2(width_ - 1, height_ - 1));
  }
  // True when xi shows inside the pixel-center rectangle [0, W-1] x [0, H-1].
  bool contains(const model::Vec2& xi) const {
    const model::Vec2 p = xi / factor_ + offset_ + 0.5 * model::Vec2(width_ - 1, height_ - 1);
    constexpr double eps = 1e-9;
    return p.x() >= -eps && p.y() >= -eps && p.x() <= width_ - 1 + eps && p.y() <= height_ - 1 + eps;
  }

 private:
  int width_;
  int height_;
  model::Vec2 offset_;
  double factor_;  // normalised units per output pixel
};

}  // namespace divcam::remap
