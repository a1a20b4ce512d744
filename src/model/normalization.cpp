#include "divcam/model/normalization.hpp"

#include <cmath>
#include <string>

#include "divcam/core/error.hpp"

namespace divcam::model {

Normalization::Normalization(int width, int height, Vec2 center_offset_px)
    : width_(width), height_(height), size_(width, height), center_offset_px_(center_offset_px) {
  if (width <= 0 || height <= 0) {
    throw Error("image size must be positive, got " + std::to_string(width) + "x" +
                std::to_string(height));
  }
  if (!center_offset_px.allFinite()) {
    throw Error("distortion center offset must be finite, got (" + std::to_string(center_offset_px.x()) + ", " +
                std::to_string(center_offset_px.y()) + ") px");
  }
  diagonal_ = std::hypot(static_cast<double>(width), static_cast<double>(height));
  inv_diagonal_ = 1.0 / diagonal_;
}

}  // namespace divcam::model
