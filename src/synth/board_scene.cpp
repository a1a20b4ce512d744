#include "divcam/synth/board_scene.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "divcam/core/error.hpp"

namespace divcam::synth {
namespace {

Vec3 on_board(const board::Vec2& p) { return {p.x(), p.y(), 0.0}; }

// A board point's pixel, forward: camera frame -> scene plane (Eq. 2) -> distort (Eq. 6)
// -> pixel (Eq. 1). nullopt where the model has none.
std::optional<Vec2> forward(const Camera& camera, const model::Normalization& norm, const Pose& board_to_camera,
                            const board::Vec2& p) {
  const auto xi = camera.scene_plane(board_to_camera.apply(on_board(p)));
  const auto x = xi ? distort(camera.lens, *xi) : std::nullopt;
  return x ? std::optional<Vec2>(norm.to_pixel(*x)) : std::nullopt;
}

Vec2 normal_of(const Vec2& axis) { return {-axis.y(), axis.x()}; }

// The point in the occluder's frame scaled to its unit disc.
Vec2 in_unit_disc(const Occluder& o, const Vec2& p) {
  const Vec2 d = p - o.center;
  return {d.dot(o.axis) / o.reach, d.dot(normal_of(o.axis)) / o.half_width};
}

// Whether the polyline through `points` (closed: a polygon with its inside) meets the
// occluder's inside: a segment passes within the unit disc, or the polygon holds its center.
bool meets(const Occluder& o, const std::vector<Vec2>& points, bool closed) {
  std::vector<Vec2> q;
  for (const Vec2& p : points) q.push_back(in_unit_disc(o, p));
  const std::size_t n = q.size(), segments = closed || n < 2 ? n : n - 1;
  bool holds_center = false;
  for (std::size_t i = 0; i < segments; ++i) {
    const Vec2& a = q[i];
    const Vec2& b = q[(i + 1) % n];
    const Vec2 ab = b - a;
    const double t = ab.squaredNorm() > 0.0 ? std::clamp(-a.dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
    if ((a + t * ab).squaredNorm() < 1.0) return true;
    if ((a.y() > 0.0) != (b.y() > 0.0) && a.x() - a.y() * ab.x() / ab.y() > 0.0) holds_center = !holds_center;
  }
  return closed && holds_center;
}

// Where the occluder comes in and how far: across, centered on the tags inside the image
// and wide enough that a long reach covers all of them; along, as far as it must to
// cover the wanted count (board_scene.hpp).
Occluder place_occluder(const Camera& camera, const std::vector<std::vector<Vec2>>& visible,
                        const Occlusion& occlusion) {
  if (visible.empty()) throw Error("occlusion: no tag of the board is inside the image");
  Occluder o;
  const Vec2 top_left(-0.5, -0.5);  // the image's outer corners, Eq. 1's convention
  const Vec2 bottom_right(camera.width - 0.5, camera.height - 0.5);
  Vec2 border = top_left;  // a point on the side's border
  switch (occlusion.side) {
    case Side::left: o.axis = Vec2::UnitX(); break;
    case Side::right: o.axis = Vec2(-1.0, 0.0); border = bottom_right; break;
    case Side::top: o.axis = Vec2::UnitY(); break;
    case Side::bottom: o.axis = Vec2(0.0, -1.0); border = bottom_right; break;
  }
  const Vec2 normal = normal_of(o.axis);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, deepest = 0.0;
  for (const auto& outline : visible)
    for (const Vec2& p : outline) {
      lo = std::min(lo, (p - border).dot(normal));
      hi = std::max(hi, (p - border).dot(normal));
      deepest = std::max(deepest, (p - border).dot(o.axis));
    }
  o.center = border + 0.5 * (lo + hi) * normal;
  o.half_width = 0.6 * (hi - lo) + 1.0;
  // The ellipses of growing reach are nested, so the count of tags met only grows: bisect.
  // At `far` every point of every outline is within half the reach and well inside
  // across, so all are met.
  const int n = static_cast<int>(visible.size());
  auto count = [&](double reach) {
    o.reach = reach;
    return static_cast<int>(
        std::count_if(visible.begin(), visible.end(), [&](const auto& outline) { return meets(o, outline, true); }));
  };
  auto least_reach = [&](double from, double to, auto enough) {
    for (int i = 0; i < 50; ++i) {
      const double mid = 0.5 * (from + to);
      (enough(count(mid)) ? to : from) = mid;
    }
    return to;
  };
  const double far = 2.0 * deepest + 2.0;
  const int wanted = std::max(1, static_cast<int>(std::lround(occlusion.fraction * n)));
  const double first = least_reach(0.0, far, [&](int c) { return c >= wanted; });
  const int covered = count(first);
  const double next = covered < n ? least_reach(first, far, [&](int c) { return c > covered; }) : far;
  o.reach = 0.5 * (first + next);
  return o;
}

// Skin under room light (B, G, R), shaded like a rounded limb (darker towards its sides)
// with a faint texture, blended in by the occluder's coverage.
void draw_occluder(cv::Mat& radiance, const Occluder& o) {
  const Radiance skin{0.36f, 0.45f, 0.62f};
  const Vec2 normal = normal_of(o.axis);
  for (int v = 0; v < radiance.rows; ++v)
    for (int u = 0; u < radiance.cols; ++u) {
      const Vec2 p(u, v);
      const auto cover = static_cast<float>(o.coverage(p));
      if (cover == 0.0f) continue;
      const double x = (p - o.center).dot(o.axis), y = (p - o.center).dot(normal);
      const double across = std::min(1.0, std::abs(y) / o.half_width);
      const double texture = 1.0 + 0.05 * std::sin(0.031 * x + 0.047 * y) +
                             0.04 * std::sin(-0.052 * x + 0.021 * y + 1.3) +
                             0.015 * std::sin(0.23 * x - 0.17 * y + 0.7);
      const Radiance value = skin * static_cast<float>((0.75 + 0.25 * std::sqrt(1.0 - across * across)) * texture);
      if (radiance.channels() == 3) {
        Radiance& r = radiance.at<Radiance>(v, u);
        r = (1.0f - cover) * r + cover * value;
      } else {
        float& r = radiance.at<float>(v, u);
        r = (1.0f - cover) * r + cover * luma(value);
      }
    }
}

}  // namespace

std::string_view name(Side side) {
  switch (side) {
    case Side::left: return "left";
    case Side::right: return "right";
    case Side::top: return "top";
    case Side::bottom: return "bottom";
  }
  return "?";
}

std::optional<Side> parse_side(std::string_view text) {
  for (const Side side : {Side::left, Side::right, Side::top, Side::bottom})
    if (text == name(side)) return side;
  return std::nullopt;
}

void Occlusion::validate() const {
  if (!(fraction >= 0.0 && fraction <= 1.0))
    throw Error("occlusion fraction " + std::to_string(fraction) + ": must be in [0, 1] of the tags in the image");
}

bool Occluder::covers(const Vec2& pixel) const { return in_unit_disc(*this, pixel).squaredNorm() < 1.0; }

double Occluder::coverage(const Vec2& pixel) const {
  const Vec2 d = pixel - center;
  const double x = d.dot(axis), y = d.dot(normal_of(axis));
  const double rho2 = x * x / (reach * reach) + y * y / (half_width * half_width);
  if (!(rho2 < 1.0)) return 0.0;
  // The depth inside the outline, to first order: (1 - rho^2) / |grad rho^2|.
  const double gradient = 2.0 * std::hypot(x / (reach * reach), y / (half_width * half_width));
  return gradient > 0.0 ? std::min(1.0, (1.0 - rho2) / (gradient * soft_edge)) : 1.0;
}

BoardScene::BoardScene(const board::Board& board, const Pose& board_pose, const BoardLook& look)
    : board_(board), world_to_board_(board_pose.inverse()), look_(look) {}

Radiance BoardScene::shade(const Vec3& origin, const Vec3& direction) const {
  const Vec3 o = world_to_board_.apply(origin);
  const Vec3 d = world_to_board_.R * direction;
  const double s = -o.z() / d.z();
  if (!(s > 0.0) || !std::isfinite(s)) return look_.background;
  const board::Vec2 p(o.x() + s * d.x(), o.y() + s * d.y());
  if (!board_.on_sheet(p)) return look_.background;
  if (o.z() < 0.0) return Radiance::all(0.5f * look_.white);  // the sheet's blank back
  return Radiance::all(board_.is_dark(p) ? look_.black : look_.white);
}

BoardTruth board_truth(const Camera& camera, const board::Board& board, const Pose& board_pose,
                       const Effects& effects, const BoardLook& look, const Occlusion& occlusion) {
  camera.validate();
  occlusion.validate();
  BoardTruth truth;
  truth.camera = camera;
  truth.spec = board.spec();
  truth.board_pose = board_pose;
  truth.board_to_camera = camera.pose * board_pose;
  truth.black_level = 255.0 * effects.exposure * look.black;
  truth.white_level = 255.0 * effects.exposure * look.white;
  truth.occlusion = occlusion;
  const model::Normalization norm = camera.normalization();
  // Projected board points (those the model maps to a pixel).
  auto project = [&](auto&& generate) {
    std::vector<Vec2> points;
    generate([&](const board::Vec2& p) {
      if (const auto px = forward(camera, norm, truth.board_to_camera, p)) points.push_back(*px);
    });
    return points;
  };
  auto outline = [&](const board::Tag& tag) {
    return project([&](auto add) {
      for (int k = 0; k < 4; ++k)
        for (int j = 0; j < 16; ++j) add(tag.corners[k] + (j / 16.0) * (tag.corners[(k + 1) % 4] - tag.corners[k]));
    });
  };
  for (const board::Tag& tag : board.tags()) {
    TagTruth t;
    t.id = tag.id;
    t.in_image = true;
    for (int k = 0; k < 4; ++k) {
      t.corners_camera[k] = truth.board_to_camera.apply(on_board(tag.corners[k]));
      t.corners_px[k] = forward(camera, norm, truth.board_to_camera, tag.corners[k]);
      const bool inside = t.corners_px[k] && t.corners_px[k]->x() >= -0.5 && t.corners_px[k]->y() >= -0.5 &&
                          t.corners_px[k]->x() <= camera.width - 0.5 && t.corners_px[k]->y() <= camera.height - 0.5;
      t.in_image = t.in_image && inside;
    }
    truth.tags.push_back(t);
  }
  for (const board::BoardLine& line : board.lines()) {
    const Vec3 a = board_pose.apply(on_board(line.point));
    const Vec3 b = board_pose.apply(on_board(line.point + line.direction));
    truth.lines.push_back({line.axis, line.index, line.far_edge, image_line(camera, a, b)});
  }
  if (occlusion.fraction == 0.0) return truth;

  std::vector<std::vector<Vec2>> visible;
  for (std::size_t i = 0; i < truth.tags.size(); ++i)
    if (truth.tags[i].in_image) visible.push_back(outline(board.tags()[i]));
  const Occluder& o = truth.occluder.emplace(place_occluder(camera, visible, occlusion));
  auto covered_share = [&](const std::vector<Vec2>& points) {
    const auto covered = std::count_if(points.begin(), points.end(), [&](const Vec2& p) { return o.covers(p); });
    return points.empty() ? 0.0 : static_cast<double>(covered) / static_cast<double>(points.size());
  };
  for (std::size_t i = 0; i < truth.tags.size(); ++i) {
    const board::Tag& tag = board.tags()[i];
    truth.tags[i].occluded = meets(o, outline(tag), true);
    truth.tags[i].occluded_share = covered_share(project([&](auto add) {
      const board::Vec2 across = tag.corners[1] - tag.corners[0], up = tag.corners[3] - tag.corners[0];
      for (int j = 0; j < 32; ++j)
        for (int k = 0; k < 32; ++k) add(tag.corners[0] + ((k + 0.5) / 32) * across + ((j + 0.5) / 32) * up);
    }));
  }
  const double step = board.spec().tag_size / 32;
  for (std::size_t i = 0; i < truth.lines.size(); ++i) {
    const board::BoardLine& line = board.lines()[i];
    std::vector<Vec2> all;
    for (const board::EdgeSegment& segment : line.segments) {
      const double length = segment.to - segment.from;
      const int n = std::max(1, static_cast<int>(std::ceil(length / step)));
      const std::vector<Vec2> points = project([&](auto add) {
        for (int j = 0; j <= n; ++j) add(line.point + (segment.from + length * j / n) * line.direction);
      });
      truth.lines[i].occluded = truth.lines[i].occluded || meets(o, points, false);
      all.insert(all.end(), points.begin(), points.end());
    }
    truth.lines[i].occluded_share = covered_share(all);
  }
  return truth;
}

BoardRendering render_board(const Camera& camera, const board::Board& board, const Pose& board_pose,
                            const Effects& effects, const RenderOptions& options, const BoardLook& look,
                            const Occlusion& occlusion) {
  effects.validate();
  BoardTruth truth = board_truth(camera, board, board_pose, effects, look, occlusion);
  cv::Mat radiance = render_radiance(BoardScene(board, board_pose, look), camera, options);
  if (truth.occluder) draw_occluder(radiance, *truth.occluder);
  return {apply_effects(radiance, camera, effects), std::move(truth)};
}

Pose frame_board(const Camera& camera, const board::Board& board, double coverage, double yaw, double pitch,
                 double roll) {
  if (!(coverage > 0.0 && coverage <= 10.0))
    throw Error("board coverage " + std::to_string(coverage) + ": must be in (0, 10] of the image height");
  const board::Vec2 size = board.sheet_max() - board.sheet_min();
  const board::Vec2 center = 0.5 * (board.sheet_max() + board.sheet_min());
  // Pinhole distance at which the sheet's larger side fills the wanted share of the image
  // (height for the rows, width for the columns).
  const double fit = std::max(size.y() / (coverage * camera.height), size.x() / (coverage * camera.width));
  const double distance = camera.focal_px() * fit;
  // Board x right, y up, z towards the camera -> camera x right, y down, z forward.
  const Mat3 facing = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Mat3 turn = (Eigen::AngleAxisd(yaw, Vec3::UnitY()) * Eigen::AngleAxisd(pitch, Vec3::UnitX()) *
                     Eigen::AngleAxisd(roll, Vec3::UnitZ()))
                        .toRotationMatrix();
  Pose in_camera;
  in_camera.R = facing * turn;
  in_camera.t = Vec3(0, 0, distance) - in_camera.R * on_board(center);
  return camera.pose.inverse() * in_camera;
}

}  // namespace divcam::synth
