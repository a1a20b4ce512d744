#include "divcam/synth/board_scene.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "divcam/core/error.hpp"

namespace divcam::synth {
namespace {

Vec3 on_board(const board::Vec2& p) { return {p.x(), p.y(), 0.0}; }

}  // namespace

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
                       const Effects& effects, const BoardLook& look) {
  camera.validate();
  BoardTruth truth;
  truth.camera = camera;
  truth.spec = board.spec();
  truth.board_pose = board_pose;
  truth.board_to_camera = camera.pose * board_pose;
  truth.black_level = 255.0 * effects.exposure * look.black;
  truth.white_level = 255.0 * effects.exposure * look.white;
  const model::Normalization norm = camera.normalization();
  for (const board::Tag& tag : board.tags()) {
    TagTruth t;
    t.id = tag.id;
    t.in_image = true;
    for (int k = 0; k < 4; ++k) {
      t.corners_camera[k] = truth.board_to_camera.apply(on_board(tag.corners[k]));
      const auto xi = camera.scene_plane(t.corners_camera[k]);  // Eq. 2
      const auto x = xi ? distort(camera.lens, *xi) : std::nullopt;  // Eq. 6
      if (x) t.corners_px[k] = norm.to_pixel(*x);  // Eq. 1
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
  return truth;
}

BoardRendering render_board(const Camera& camera, const board::Board& board, const Pose& board_pose,
                            const Effects& effects, const RenderOptions& options, const BoardLook& look) {
  const BoardScene scene(board, board_pose, look);
  return {render(scene, camera, effects, options), board_truth(camera, board, board_pose, effects, look)};
}

Pose frame_board(const Camera& camera, const board::Board& board, double coverage, double yaw, double pitch,
                 double roll) {
  if (!(coverage > 0.0 && coverage <= 10.0))
    throw Error("board coverage " + std::to_string(coverage) + ": must be in (0, 10] of the image height");
  const board::Vec2 size = board.sheet_max() - board.sheet_min();
  const board::Vec2 centre = 0.5 * (board.sheet_max() + board.sheet_min());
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
  in_camera.t = Vec3(0, 0, distance) - in_camera.R * on_board(centre);
  return camera.pose.inverse() * in_camera;
}

}  // namespace divcam::synth
