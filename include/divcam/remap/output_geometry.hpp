// Where the undistorted image is placed in the output frame: the output policies (how much
// of the undistorted view a frame of a given size shows) and the geometry they give.
//
// Output pixel (u, v) shows the undistorted point
//   xi = scale * (2 (u - du) + 1 - W_out, 2 (v - dv) + 1 - H_out) / sqrt(W^2 + H^2),
// Eq. 1 of the *source* size W x H with the distortion center offset (du, dv) rounded to
// half pixels (so that the map mirrors onto the pixel grid; undistort_map.hpp): at scale
// 1 one output pixel is one source pixel at the distortion center.
#pragma once

#include <string>
#include <string_view>

#include "divcam/model/normalization.hpp"
#include "divcam/remap/radial_map.hpp"

namespace divcam::remap {

enum class Policy {
  center,  // scale 1: the undistorted and distorted images agree at the center (Sec. 3.2)
  fit,     // the smallest scale at which every source pixel is visible
  crop,    // the largest scale at which no output pixel is invalid
  scale,   // the explicit OutputGeometry::scale
};

struct OutputGeometry {
  Policy policy = Policy::center;
  double scale = 1.0;  // used by Policy::scale only
  int width = 0;       // output size; 0 = the source size
  int height = 0;
};

// "center", "fit", "crop" or "scale:S" (S > 0). Throws divcam::Error naming the text.
OutputGeometry parse_output_geometry(std::string_view text);
std::string to_string(const OutputGeometry& geometry);

// The scale of the formula above that `geometry` asks for. Throws divcam::Error when the
// policy cannot be met (e.g. `fit` when the source border crosses the singular circle
// C_alpha of Sec. 4.7, so some source pixels have no undistorted position).
double solve_scale(const model::Normalization& source, const RadialMap& lens,
                   const OutputGeometry& geometry);

}  // namespace divcam::remap
