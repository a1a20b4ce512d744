// Test helpers that measure edges and corners in a rendered image independently of the
// renderer: sub-pixel edge positions from the area under the intensity profile (for a
// straight edge through a pixel row, the white coverage of a row of box-filtered pixels
// equals the distance from the edge to the window's end, at the row's center), then
// quadratic fits of the two edges at a corner and their intersection.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <opencv2/core.hpp>
#include <vector>

namespace divcam::synth::testing {

using Vec2 = Eigen::Vector2d;

// The edge crossing nearest to `near` along the row (horizontal=true) or column through
// it, from the profile over +-half_window pixels; black and white are the pure levels.
// nullopt if the window does not show one clean dark/light transition.
std::optional<Vec2> edge_crossing(const cv::Mat& grey, const Vec2& near, bool along_row, int half_window,
                                  double black, double white);

// Sub-pixel edge points along the image of a straight edge from `from` towards `to`
// (pixels), between distances `start` and `stop` from `from`, one per pixel row/column.
std::vector<Vec2> edge_points(const cv::Mat& grey, const Vec2& from, const Vec2& to, double start, double stop,
                              int half_window, double black, double white);

// The corner where the edges towards `a` and towards `b` meet near `seed`: each edge's
// points fitted by a quadratic across its direction, intersected. nullopt if an edge has
// too few clean points.
std::optional<Vec2> locate_corner(const cv::Mat& grey, const Vec2& seed, const Vec2& a, const Vec2& b,
                                  double black, double white);

}  // namespace divcam::synth::testing
