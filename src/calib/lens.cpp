#include "divcam/calib/lens.hpp"

#include <string>

#include "divcam/core/error.hpp"
#include "divcam/model/division.hpp"
#include "divcam/model/iterated.hpp"

namespace divcam::calib {

Lens lens_of(const Calibration& c, int width, int height, std::string_view what) {
  if (c.width != width || c.height != height)
    throw Error(std::string(what) + " holds for " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                " frames, the frames are " + std::to_string(width) + "x" + std::to_string(height));
  model::Normalization normalization(width, height, c.center_px);
  switch (c.model) {
    case LensModel::iterated2:
      return {normalization, remap::radial_map_of(model::IteratedDivisionModel({c.alpha1, c.alpha2}))};
    case LensModel::division: break;
  }
  return {normalization, remap::radial_map_of(model::DivisionModel(c.alpha))};
}

Calibration division_calibration(double alpha, int width, int height) {
  Calibration c;
  c.model = LensModel::division;
  c.alpha = alpha;
  c.width = width;
  c.height = height;
  return c;
}

Calibration resized(const Calibration& c, int width, int height) {
  Calibration out = c;
  const model::Vec2 scale(static_cast<double>(width) / c.width, static_cast<double>(height) / c.height);
  out.center_px = c.center_px.cwiseProduct(scale);
  out.width = width;
  out.height = height;
  return out;
}

}  // namespace divcam::calib
