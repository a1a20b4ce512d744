// AprilTag boards in front of the synthetic camera, and their exact ground truth.
//
// The truth is computed FORWARD through the model, independently of the renderer's
// backward ray casting: board point -> camera frame -> scene plane (Eq. 2) -> distort
// (Eq. 6 for the division lens) -> pixel (Eq. 1).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>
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

// Partial occlusion: a hand or arm between the camera and the board, reaching in from one
// side of the image over a share of the board's tags.
//
// It is drawn in image space over the rendered radiance (before every camera effect, so it
// is lit, blurred and noisy like the board), not cast as a 3D object: its outline is then
// an exact ellipse in pixels, which the truth tests each tag's and line's forward-projected
// outline against, and it can be placed to cover a wanted number of tags whatever the
// board's pose. An arm close to the lens is out of focus: its edge is soft, and its
// skin-like grey is shaded like a rounded limb with a faint texture.
enum class Side : std::uint8_t { left, right, top, bottom };
std::string_view name(Side side);
std::optional<Side> parse_side(std::string_view text);

struct Occlusion {
  double fraction = 0.0;  // share of the tags inside the image to cover, partly or fully (0: none)
  Side side = Side::left; // where it reaches in from
  // Throws divcam::Error unless 0 <= fraction <= 1.
  void validate() const;
};

// The placed occluder: the ellipse |(p - center) in (axis, normal) / (reach, half_width)| < 1
// in pixels (p as in Eq. 1's pixel convention). Its coverage is 0 on the ellipse and grows
// linearly to 1 at `soft_edge` pixels inside, so exactly the points inside are covered.
struct Occluder {
  Vec2 center = Vec2::Zero();  // on the image border of `side`
  Vec2 axis = Vec2::UnitX();   // unit, into the image
  double reach = 0.0;          // semi-axis along `axis`: how far it reaches in
  double half_width = 0.0;     // semi-axis across
  double soft_edge = 2.0;

  bool covers(const Vec2& pixel) const;
  double coverage(const Vec2& pixel) const;  // 0..1
};

struct TagTruth {
  int id = 0;
  std::array<Vec3, 4> corners_camera;              // camera frame, metres (board.hpp order)
  std::array<std::optional<Vec2>, 4> corners_px;   // forward projection; nullopt if none
  bool in_image = false;                           // all four corners inside the image
  // occluded: some of the tag's square lies under the occluder (its outline, projected
  // forward at 16 points a side, meets the ellipse); occluded_share: the covered share of
  // its area (a 32 x 32 grid of points of the square, projected forward).
  bool occluded = false;
  double occluded_share = 0.0;
};

// A board line and its image (image_line.hpp).
struct LineTruth {
  board::BoardLine::Axis axis = board::BoardLine::Axis::row;
  int index = 0;
  bool far_edge = false;
  ImageLine image;
  // occluded: some of its edge segments (board.hpp; points every 1/32 tag, projected
  // forward) lie under the occluder; occluded_share: the covered share of their length.
  bool occluded = false;
  double occluded_share = 0.0;
};

struct BoardTruth {
  Camera camera;
  board::BoardSpec spec;
  Pose board_pose;       // board -> world
  Pose board_to_camera;  // camera.pose * board_pose
  double black_level = 0.0;  // grey levels of the print before the light ramp, vignetting and noise
  double white_level = 0.0;
  std::vector<TagTruth> tags;
  std::vector<LineTruth> lines;
  Occlusion occlusion;
  std::optional<Occluder> occluder;  // placed when occlusion.fraction > 0
};

// With an occlusion, the occluder is placed so that it covers round(fraction * n) of the n
// tags inside the image (at least one), or the fewest tags above that count that it can
// (tags at the same depth from its side are reached together); its tip then lies half way
// between the last tag it covers and the next. Throws divcam::Error when no tag is in the
// image.
BoardTruth board_truth(const Camera& camera, const board::Board& board, const Pose& board_pose,
                       const Effects& effects = {}, const BoardLook& look = {}, const Occlusion& occlusion = {});

struct BoardRendering {
  cv::Mat image;  // CV_8UC1, or CV_8UC3 with options.colour (CV_16U above 8 bits)
  BoardTruth truth;
};

BoardRendering render_board(const Camera& camera, const board::Board& board, const Pose& board_pose,
                            const Effects& effects = {}, const RenderOptions& options = {},
                            const BoardLook& look = {}, const Occlusion& occlusion = {});

// A board pose (board -> world) that puts the board's sheet centered in front of the camera,
// its height filling `coverage` of the image height, then turned about its own center by
// yaw (about the board's y axis), pitch (x) and roll (z), radians.
Pose frame_board(const Camera& camera, const board::Board& board, double coverage = 0.7, double yaw = 0.0,
                 double pitch = 0.0, double roll = 0.0);

}  // namespace divcam::synth
