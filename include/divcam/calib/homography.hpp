// The board plane's homography into the undistorted (scene) plane, and the adjusted
// focal length c it implies (Sec. 3.2).
#pragma once

#include <optional>
#include <span>

#include "divcam/model/types.hpp"

namespace divcam::calib {

using model::Mat3;
using model::Vec2;
using model::Vec3;

// Normalised DLT (Hartley) for to ~ H from: at least 4 point pairs, no 3 collinear.
// std::nullopt when the points do not determine H.
std::optional<Mat3> homography_from_points(std::span<const Vec2> from, std::span<const Vec2> to);

// The same from line correspondences (homogeneous lines l_to ~ H^-T l_from), at least 4
// lines with both directions present. Edge lines fitted to hundreds of points each
// determine H far better than detector corners.
std::optional<Mat3> homography_from_lines(std::span<const Vec3> from, std::span<const Vec3> to);

// The adjusted focal length c from homographies of metric planes into the scene plane
// (Eq. 2: xi = c X / Z, principal point at the distortion center, square pixels): each H
// ~ diag(c, c, 1) [r1 r2 t] gives Zhang's two constraints, linear in w = 1 / c^2,
// solved in least squares. std::nullopt when the planes face the camera too squarely for
// c to show (w not positive, or its relative uncertainty from the spread of the
// constraints above 10%, or c above 20, a field of view no real lens calibrated here has).
std::optional<double> focal_length_from_homographies(std::span<const Mat3> homographies);

}  // namespace divcam::calib
