// Parallel railway tracks on ballast under a sky, with straight decoys beside them and an
// optional curve, and the exact truth the rail meter is measured against (paper,
// Sec. 4.10).
//
// World frame: x across the tracks (to the right), y along them (forward), z up; the
// ballast is the plane z = 0. Track centers are RailsSpec::track_x(), left to right: by
// default two tracks at x = 0 and x = d, so that rails 1..4 have their head center lines at
// x_k = -g/2, g/2, d - g/2, d + g/2 and z = head_height, s_2 - s_1 = s_4 - s_3 = g and
// s_3 - s_1 = s_4 - s_2 = d (Fig. 7). With a curve, everything parallel to the tracks
// (rails, sleepers, decoys) follows circles about one center beyond y = curve_start.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "divcam/synth/camera.hpp"
#include "divcam/synth/image_line.hpp"
#include "divcam/synth/render.hpp"

namespace divcam::synth {

// Straight lines along the tracks that are not rails.
enum class DecoyKind : std::uint8_t {
  kerb,        // a raised concrete kerb centered on x: one bright ridge
  platform,    // a platform whose edge is at x: a tall bright block with a bright edge strip
  embankment,  // the ground turns from ballast to dark grass at x
};
std::string_view name(DecoyKind kind);
std::optional<DecoyKind> parse_decoy_kind(std::string_view text);

struct Decoy {
  DecoyKind kind = DecoyKind::kerb;
  // A kerb's center line; a platform's or an embankment's edge, the platform or the grass
  // lying beyond it, on the side away from x = 0.
  double x = 0.0;

  // The side the platform or the grass lies on: +1 right (x >= 0), -1 left; 0 for a kerb.
  int beyond() const;
};

// "KIND:X", e.g. "kerb:2.4". Throws divcam::Error naming the text and what is allowed.
Decoy parse_decoy(std::string_view text);

struct RailsSpec {
  double gauge = 1.5;             // g: between rail-head center lines (1.435 m + 0.07 m)
  double head_width = 0.07;       // rail head, metres
  double head_height = 0.16;      // top of the head above the ballast
  double track_distance = 4.5;    // d: track center to track center, when `tracks` is empty
  // Track centers x, left to right (1..8 tracks); empty: the two tracks 0 and track_distance.
  std::vector<double> tracks;
  double sleeper_spacing = 0.6;   // along the track
  double sleeper_width = 0.26;    // along the track
  double sleeper_length = 2.6;    // across the track
  std::vector<Decoy> decoys;
  double kerb_width = 0.15;
  double kerb_height = 0.12;
  double platform_height = 0.9;
  double platform_strip = 0.3;    // the bright strip along the platform's edge, on top
  // 0: straight. Else the signed radius (> 0 bends right) of the circle the track at x = 0
  // follows beyond y = curve_start; every line x = u of the straight part follows the
  // concentric circle of radius |curve_radius - u| about (curve_radius, curve_start).
  double curve_radius = 0.0;
  double curve_start = 40.0;
  // Tracks that converge or diverge (points, a crossover, a station throat): per track, in
  // the order of track_x(), dx/dy of its center line, which crosses y = 0 at its x. Empty:
  // all along +y. Straight tracks without decoys only. A sloped track's rails lie gauge
  // apart along x (gauge / hypot(1, slope) square to them), its heads head_width wide
  // square to them, its sleepers square to y. Checked to keep the tracks' sleepers apart
  // for 50 m ahead of y = 0; beyond, converging tracks may cross. The camera's drive
  // (RailsView::shutter_travel) stays along +y.
  std::vector<double> track_slopes;

  // Throws divcam::Error naming the field and the allowed range.
  void validate() const;
  // The track centers x, left to right.
  std::vector<double> track_x() const;
  // x of rail k = 0 .. 2 * tracks - 1 (left to right; 2 t and 2 t + 1 are track t's), at y = 0.
  double rail_x(int k) const;
  // dx/dy of track t (track_slopes, else 0).
  double track_slope(int t) const;
  // The ground point (x, y) in track coordinates (u, s): u the x of the line parallel to
  // the tracks through it, s the distance along the track at x = 0. (x, y) itself on the
  // straight part.
  Vec2 track_coordinates(double x, double y) const;
};

struct RailsLook {
  float ballast = 0.42f;          // mean grey of the ballast
  float ballast_texture = 0.18f;  // amplitude of its stone texture (0: flat)
  float sleeper = 0.30f;
  float rail_top = 0.85f;         // the polished head
  float rail_side = 0.22f;
  float kerb_top = 0.75f;         // concrete, brighter than the ballast
  float kerb_side = 0.6f;
  float platform_top = 0.62f;
  float platform_side = 0.48f;
  float platform_edge = 0.92f;    // the strip along the platform's edge
  float grass = 0.2f;             // beyond an embankment's edge
  float grass_texture = 0.05f;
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
  // Metres the camera drives along the track while the shutter is open: the ground
  // streams away from the vanishing point (motion blur along the track; the rails, which
  // run along it, stay sharp across). The pose is the middle of the drive.
  double shutter_travel = 0.0;

  // The driver's view from a cab on the left track: the vanishing point is in the image.
  static RailsView cab();
  // A camera on a high pole beside the tracks, looking down at them.
  static RailsView pole();
  // World -> camera pose. Throws divcam::Error for a pitch outside [-1.5, 1.5] or a
  // shutter_travel outside [0, 10].
  Pose pose() const;
};

class RailsScene : public Scene {
 public:
  explicit RailsScene(const RailsSpec& spec, const RailsLook& look = {});
  Radiance shade(const Vec3& origin, const Vec3& direction) const override;

 private:
  struct Hit {
    double t = 0.0;
    bool top = false;  // entered through the top face, else a side
  };
  // The ray's entry into the band u0 <= u <= u1, z0 <= z <= z1 along the tracks (u0 or u1
  // may be infinite), at t > 0 and before t = nearest. A band of a sloped track lies
  // between x = u0 + slope y and x = u1 + slope y.
  std::optional<Hit> band(const Vec3& o, const Vec3& d, double u0, double u1, double z0, double z1,
                          double nearest, double slope = 0.0) const;
  Radiance ground(double x, double y) const;
  RailsSpec spec_;
  RailsLook look_;
  std::vector<double> tracks_;  // spec_.track_x()
  std::vector<double> rails_;   // spec_.rail_x(k)
  std::vector<double> slopes_;  // spec_.track_slope(t)
};

struct RailTruth {
  double x = 0.0;     // world x of the head center line
  Vec3 point;         // a point of the 3D center line (world)
  Vec3 direction;     // its unit direction: +y, turned by its track's slope
  ImageLine center;   // the head center line
  ImageLine left;     // the head's left and right edges (x -+ head_width/2)
  ImageLine right;
};

struct TrackTruth {
  double x = 0.0;                  // center
  std::array<RailTruth, 2> rails;  // left, right
};

struct TrackPairTruth {
  int left = 0, right = 1;  // adjacent tracks (indices into RailsTruth::tracks)
  double distance = 0.0;    // center to center across y = 0
  double rate = 0.0;        // the change of that distance per metre of y (the slopes' difference)
};

struct DecoyTruth {
  Decoy decoy;
  Vec3 point;       // a point of its main edge (world): a kerb's top center line, a
                    // platform's top edge, the embankment's line on the ground
  ImageLine edge;   // that edge's image
};

// Image lines are the lines' straight parts (y < curve_start with a curve).
struct RailsTruth {
  Camera camera;  // with the view's pose
  RailsSpec spec;
  RailsView view;
  std::vector<TrackTruth> tracks;     // left to right
  std::optional<int> ego_track;       // the track whose rails straddle the camera
  std::vector<TrackPairTruth> pairs;  // every adjacent pair, left to right
  // The pair of tracks whose four rails `rails` holds: the ego track (else the track
  // nearest the camera) and its right neighbour, or its left one at the right end; none
  // with a single track. The default layout's is its only pair, tracks 0 and 1.
  std::optional<int> rails_pair;      // index into pairs
  std::vector<RailTruth> rails;       // the rails_pair's four rails, left to right (the lone track's two)
  std::vector<DecoyTruth> decoys;
  std::optional<Vec2> vanishing_point_px;  // of +y (the rails without track_slopes), forward through the lens
};

RailsTruth rails_truth(const Camera& camera, const RailsSpec& spec, const RailsView& view);

struct RailsRendering {
  cv::Mat image;
  RailsTruth truth;
};

// Renders with camera.pose replaced by view.pose(); with view.shutter_travel, the mean of
// the radiance over the drive (one sample per 2.5 cm at 640 px across, finer on wider
// images), then the effects.
RailsRendering render_rails(const Camera& camera, const RailsSpec& spec, const RailsView& view,
                            const Effects& effects = {}, const RenderOptions& options = {},
                            const RailsLook& look = {});

}  // namespace divcam::synth
