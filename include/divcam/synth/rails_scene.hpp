// Two parallel straight railway tracks (four rails) on ballast under a sky, and the exact
// truth the rail meter is measured against (paper, Sec. 4.10).
//
// World frame: x across the tracks (to the right), y along them (forward), z up; the
// ballast is the plane z = 0. Rail k (1..4, left to right) has its head centre line at
// x_k = -g/2, g/2, d - g/2, d + g/2 and z = head_height, so that s_2 - s_1 = s_4 - s_3 = g
// and s_3 - s_1 = s_4 - s_2 = d (Fig. 7): the left track is centred on x = 0.
#pragma once

#include <array>

#include "divcam/synth/camera.hpp"
#include "divcam/synth/image_line.hpp"
#include "divcam/synth/render.hpp"

namespace divcam::synth {

struct RailsSpec {
  double gauge = 1.5;             // g: between rail-head centre lines (1.435 m + 0.07 m)
  double head_width = 0.07;       // rail head, metres
  double head_height = 0.16;      // top of the head above the ballast
  double track_distance = 4.5;    // d: track centre to track centre
  double sleeper_spacing = 0.6;   // along the track
  double sleeper_width = 0.26;    // along the track
  double sleeper_length = 2.6;    // across the track

  // Throws divcam::Error naming the field and the allowed range.
  void validate() const;
  // x of rail k = 0..3 (left to right).
  double rail_x(int k) const;
};

struct RailsLook {
  float ballast = 0.42f;          // mean grey of the ballast
  float ballast_texture = 0.18f;  // amplitude of its stone texture (0: flat)
  float sleeper = 0.30f;
  float rail_top = 0.85f;         // the polished head
  float rail_side = 0.22f;
  Radiance sky_horizon{0.92f, 0.86f, 0.80f};  // B, G, R
  Radiance sky_zenith{0.85f, 0.55f, 0.35f};
};

// Where the camera stands and looks: at (lateral, along, height), turned by yaw (to the
// right, about z), pitch (down) and roll (about the optical axis), radians.
struct RailsView {
  double lateral = 0.0;
  double along = 0.0;
  double height = 3.0;
  double yaw = 0.0;
  double pitch = 0.08;
  double roll = 0.0;

  // The driver's view from a cab on the left track: the vanishing point is in the image.
  static RailsView cab();
  // A camera on a high pole beside the tracks, looking down at them.
  static RailsView pole();
  // World -> camera pose.
  Pose pose() const;
};

class RailsScene : public Scene {
 public:
  explicit RailsScene(const RailsSpec& spec, const RailsLook& look = {});
  Radiance shade(const Vec3& origin, const Vec3& direction) const override;

 private:
  Radiance ground(double x, double y) const;
  RailsSpec spec_;
  RailsLook look_;
};

struct RailTruth {
  double x = 0.0;     // world x of the head centre line
  Vec3 point;         // a point of the 3D centre line (world)
  Vec3 direction;     // its unit direction (+y)
  ImageLine centre;   // the head centre line
  ImageLine left;     // the head's left and right edges (x -+ head_width/2)
  ImageLine right;
};

struct RailsTruth {
  Camera camera;  // with the view's pose
  RailsSpec spec;
  RailsView view;
  std::array<RailTruth, 4> rails;
  std::optional<Vec2> vanishing_point_px;  // of the rails (+y), forward through the lens
};

RailsTruth rails_truth(const Camera& camera, const RailsSpec& spec, const RailsView& view);

struct RailsRendering {
  cv::Mat image;
  RailsTruth truth;
};

// Renders with camera.pose replaced by view.pose().
RailsRendering render_rails(const Camera& camera, const RailsSpec& spec, const RailsView& view,
                            const Effects& effects = {}, const RenderOptions& options = {},
                            const RailsLook& look = {});

}  // namespace divcam::synth
