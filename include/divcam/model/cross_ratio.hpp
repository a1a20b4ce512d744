// The cross-ratio of four collinear points, or by duality of four concurrent lines
// (paper, Sec. 4.9, Eq. 21-23).
//
// Eq. 21 on homogeneous vectors:
//
//     (a, b; c, d) = |a c o| |d b o| / (|a d o| |c b o|),
//
// |u v o| the 3x3 determinant, o any point off the common line. Each input appears once
// above and once below, so the result does not depend on the scale of any input, and it
// is invariant under homographies (Richter-Gebert 2011, Lemma 4.5).
//
// Measured input is never exactly collinear. The four vectors are scaled to unit length
// and o is taken as the unit normal of the plane through the origin that fits them best
// in least squares (the smallest right singular vector of the 4x3 stack). Since
// |u v o| ignores the components of u and v along o, that is the same as projecting the
// four points orthogonally onto the best-fit line first; the residual is reported.
#pragma once

#include <array>
#include <optional>

#include "divcam/model/types.hpp"

namespace divcam::model {

struct CrossRatio {
  double value;         // (a, b; c, d) of Eq. 21
  // Smallest over largest singular value of the four unit vectors: 0 for exactly collinear
  // points (concurrent lines), and roughly the angle by which they miss a common line.
  double collinearity;
  Vec3 line;  // o of Eq. 21: the unit best-fit line (for lines: their common point)
  // d value / d input k, to first order with o held fixed (o does not matter to first
  // order for collinear input). Orthogonal to input k, as value ignores its scale.
  std::array<Vec3, 4> gradient;
};

// Eq. 21 of four homogeneous points (a, b; c, d). std::nullopt if an input is zero or not
// finite, if the four are one point, or if a denominator vanishes (a == d or c == b, where
// the cross-ratio is infinite).
std::optional<CrossRatio> cross_ratio(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

// Eq. 21 of four affine points, homogenised as (x, 1).
std::optional<CrossRatio> cross_ratio(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d);

// The cross-ratio (L1, L2; L3, L4) of four concurrent homogeneous lines: by duality the
// cross-ratio of their coordinate vectors as points of the dual plane (Sec. 4.9). It
// equals that of the four points where any fifth line crosses them.
inline std::optional<CrossRatio> cross_ratio_of_concurrent_lines(const Vec3& l1, const Vec3& l2,
                                                                 const Vec3& l3, const Vec3& l4) {
  return cross_ratio(l1, l2, l3, l4);
}

}  // namespace divcam::model
