// Pixel <-> normalised sensor coordinates (paper, Eq. 1): the origin at the sensor
// center, the sensor diagonal scaled to 2 so that the whole sensor fits the unit disk.
#pragma once

#include "divcam/model/types.hpp"

namespace divcam::model {

// Pixel positions use the OpenCV convention: (u, v) = (column, row), the center of the
// pixel in column C and row R sits at (C, R). Eq. 1 for pixel centers then reads
// x = (2u + 1 - W) / sqrt(W^2 + H^2).
//
// `center_offset_px` moves the distortion center away from the sensor center (real
// lenses are a few pixels off; the paper assumes zero).
class Normalization {
 public:
  Normalization(int width, int height, Vec2 center_offset_px = Vec2::Zero());

  // Eq. 1.
  Vec2 to_normalized(const Vec2& pixel) const {
    return (2.0 * (pixel - center_offset_px_) + Vec2::Ones() - size_) * inv_diagonal_;
  }
  // Eq. 1 solved for the pixel.
  Vec2 to_pixel(const Vec2& x) const {
    return 0.5 * (x * diagonal_ - Vec2::Ones() + size_) + center_offset_px_;
  }

  int width() const { return width_; }
  int height() const { return height_; }
  const Vec2& center_offset_px() const { return center_offset_px_; }
  // Pixels per normalised unit (half the sensor diagonal in pixels).
  double pixels_per_unit() const { return 0.5 * diagonal_; }

 private:
  int width_;
  int height_;
  Vec2 size_;
  Vec2 center_offset_px_;
  double diagonal_;
  double inv_diagonal_;
};

}  // namespace divcam::model
