// A calibration's lens as the remap LUT takes it: the one place a calibration (a file,
// a board calibration, a fixed alpha) becomes Eq. 1's normalisation and a radial map.
// divcamd, `divcam undistort` and `divcam measure` all read their lens through it, so
// one file gives every one of them the same lens.
#pragma once

#include <string_view>

#include "divcam/calib/calibration_file.hpp"
#include "divcam/model/normalization.hpp"
#include "divcam/remap/radial_map.hpp"

namespace divcam::calib {

struct Lens {
  model::Normalization normalization;  // Eq. 1 for the frames, about the calibrated center
  remap::RadialMap radial;             // Eq. 3 / 6 (division), Eq. 34 / 35 (iterated2)
};

// The lens of `c` for frames of `width` x `height`. Throws divcam::Error "<what> holds
// for WxH frames, the frames are WxH" when the calibration is for another size (Eq. 1
// depends on it).
Lens lens_of(const Calibration& c, int width, int height, std::string_view what = "the calibration");

// A calibration of the division model with `alpha` about the sensor center, for frames of
// `width` x `height` (a lens given by its alpha alone).
Calibration division_calibration(double alpha, int width, int height);

// `c` for frames of another size (a camera granted another mode): the alphas are relative
// to the frame diagonal and stay, the center's offset scales with the frame.
Calibration resized(const Calibration& c, int width, int height);

}  // namespace divcam::calib
