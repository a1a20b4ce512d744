// Distorted lines through one sensor point (paper, Sec. 4.11, Eq. 29-33): what a single
// edge point x with its edge normal w and the arc's curvature kappa say about the circle,
// and, if alpha is unknown, about alpha.
//
// Centers are homogeneous, (m, 1) ~ (n, s), as in circle.hpp; the normal w is any nonzero
// vector perpendicular to the arc at x. It is scaled to unit length and, as the paper
// requires, turned so that <w, x> >= 0; kappa is signed: positive when the center lies on
// the side w points to (Eq. 30: m = x + w/kappa).
#pragma once

#include <optional>

#include "divcam/model/types.hpp"

namespace divcam::model {

// Eq. 29: the centers of all distorted lines through x lie on <x, m> = (1 + alpha x^2)/(2 alpha),
// as a line in the homogeneous center space: 2 alpha <x, n> - (1 + alpha x^2) s = 0, i.e.
// the homogeneous line (2 alpha x, -(1 + alpha x^2)).
Vec3 center_line_through_point(const Vec2& x, double alpha);

// Eq. 31: kappa = 2 alpha <w, x> / (1 - alpha x^2), the signed curvature of the distorted
// line through x with normal w. std::nullopt where 1 - alpha x^2 = 0 (the fold of Eq. 3
// for alpha > 0, where the arc through x is tangent to the domain boundary), or for a zero
// or non-finite w.
std::optional<double> arc_curvature(const Vec2& x, const Vec2& normal, double alpha);

// Eq. 32: m = x + (1 - alpha x^2) / (2 alpha <w, x>) w, homogeneous:
// (2 alpha <w, x> x + (1 - alpha x^2) w, 2 alpha <w, x>). At infinity (s = 0) for
// radial arcs (<w, x> = 0), which are lines through the origin. std::nullopt for a zero
// or non-finite w.
std::optional<Vec3> arc_center(const Vec2& x, const Vec2& normal, double alpha);

// Eq. 33: the alpha the triplet (x, w, kappa) votes for, from 1/alpha = x^2 + 2 <w, x>/kappa:
// alpha = kappa / (kappa x^2 + 2 <w, x>) (0 for a straight arc, kappa = 0). std::nullopt
// where that is infinite or the input is not finite.
std::optional<double> alpha_vote(const Vec2& x, const Vec2& normal, double curvature);

}  // namespace divcam::model
