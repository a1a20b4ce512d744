// AprilTag boards in front of the synthetic camera, and their exact ground truth.
//
// The truth is computed FORWARD through the model, independently of the renderer's
// backward ray casting: board point -> camera frame -> scene plane (Eq. 2) -> distort
// (Eq. 6 for the division lens) -> pixel (Eq. 1).
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "divcam/board/board.hpp"
#include "divcam/synth/camera.hpp"
#include "divcam/synth/image_line.hpp"
#include "divcam/synth/render.hpp"

namespace divcam::synth {

// Reflectances of the print and the room behind the board.
struct BoardLook {
  float black = 0.06f;
  float white = 0.90f;
  Radiance background{0.30f, 0.33f, 0.36f};  // B, G, R
};

class BoardScene : public Scene {
 public:
  // board_pose maps board coordinates (board.hpp) into the world.
  BoardScene(const board::Board& board, const Pose& board_pose, const BoardLook& look = {});
  Radiance shade(const Vec3& origin, const Vec3& direction) const override;

 private:
  const board::Board& board_;
  Pose world_to_board_;
  BoardLook look_;
};

struct TagTruth {
  int id = 0;
  std::array<Vec3, 4> corners_camera;              // camera frame, metres (board.hpp order)
  std::array<std::optional<Vec2>, 4> corners_px;   // forward projection; nullopt if none
  bool in_image = false;                           // all four corners inside the image
};

// A board line and its image (image_line.hpp).
struct LineTruth {
  board::BoardLine::Axis axis = board::BoardLine::Axis::row;
  int index = 0;
  bool far_edge = false;
  ImageLine image;
};

struct BoardTruth {
  Camera camera;
  board::BoardSpec spec;
  Pose board_pose;       // board -> world
  Pose board_to_camera;  // camera.pose * board_pose
  double black_level = 0.0;  // grey levels of the print before noise and vignetting
  double white_level = 0.0;
  std::vector<TagTruth> tags;
  std::vector<LineTruth> lines;
};

BoardTruth board_truth(const Camera& camera, const board::Board& board, const Pose& board_pose,
                       const Effects& effects = {}, const BoardLook& look = {});

struct BoardRendering {
  cv::Mat image;  // CV_8UC1, or CV_8UC3 with options.colour
  BoardTruth truth;
};

BoardRendering render_board(const Camera& camera, const board::Board& board, const Pose& board_pose,
                            const Effects& effects = {}, const RenderOptions& options = {},
                            const BoardLook& look = {});

// A board pose (board -> world) that puts the board's sheet centred in front of the camera,
// its height filling `coverage` of the image height, then turned about its own centre by
// yaw (about the board's y axis), pitch (x) and roll (z), radians.
Pose frame_board(const Camera& camera, const board::Board& board, double coverage = 0.7, double yaw = 0.0,
                 double pitch = 0.0, double roll = 0.0);

}  // namespace divcam::synth
