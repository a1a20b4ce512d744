// Which of the detected lines are tracks, and which four rails are two neighbouring
// tracks (paper, Sec. 4.9-4.10).
//
// The four rails are parallel lines of the ground plane, so their scene-plane lines are
// concurrent (they meet in the vanishing point) and their circle centers collinear.
// Ordered across the tracks, rails 1, 2 and 3, 4 are the pairs spaced by the gauge, and
// d = sqrt((m1, m4; m3, m2)) g (Eq. 28). Sleepers fail the concurrency test or cover
// short arcs. Kerbs, lane edges and road markings along the tracks are concurrent with
// the rails, and any four concurrent lines give some d by Eq. 28 (four lines have one
// cross-ratio, which Eq. 28 spends on d/g). What rejects them is that both tracks have
// the same gauge, checked against a second piece of geometry, the horizon (see
// gauge_tilt_deg below), and that a track's two rails are neighbours with a partner track
// (find_tracks).
#pragma once

#include <array>
#include <optional>
#include <span>
#include <vector>

#include "divcam/model/normalization.hpp"
#include "divcam/model/rail_distance.hpp"
#include "divcam/rails/types.hpp"
#include "rail_fit.hpp"

namespace divcam::rails {

struct TrackSelection {
  // Indices into the candidates, in order across the tracks, left to right in the image.
  std::array<int, 4> rails;
  model::RailDistance distance;
  // The largest angle (degrees) by which a rail misses the common vanishing point: between
  // its scene-plane line and the line from its point centroid to that point.
  double concurrency_deg = 0.0;
  // Equal gauges. On a transversal parallel to the horizon the undistorted image is an
  // affine copy of the ground line beneath it (that ground line is parallel to the image
  // plane), so there the image spacings of rails 1, 2 and of 3, 4 are equal, both being
  // g (over the same cosine of the crossing angle). For a camera without roll the horizon
  // is horizontal in the undistorted image. This is the tilt (degrees, from the image
  // rows) of the transversal direction nearest the rows on which the two spacings are
  // equal, i.e. the roll the four lines imply; std::nullopt when there is none within
  // 45 degrees. A kerb in a rail's place implies a large roll.
  std::optional<double> gauge_tilt_deg;
};

// A track: two concurrent candidates one gauge apart (checked against its neighbours).
struct Track {
  std::array<int, 2> rails;  // indices into the candidates, left then right
  // Lateral coordinates: where a line through the vanishing point crosses a row below it
  // (scene plane, rows turned by the roll), per unit of that row's depth, 0 on the camera's
  // own line (through the vanishing point, across the rows). Such lines cut every row in proportion
  // to their ground positions, so for a camera at height H and pitch p every track's width
  // is g cos(p) / H, in every frame of a fixed camera.
  double position = 0.0;  // of its center
  double width = 0.0;
};

// Two neighbouring tracks measured by Eq. 28.
struct TrackPair {
  int left = 0, right = 0;  // indices into TrackLayout::tracks
  TrackSelection selection;
};

// Every track in view, from one frame's candidates (find_tracks).
struct TrackLayout {
  model::Vec3 vanishing_point;  // of the concurrent candidates, scene plane, homogeneous
  std::vector<int> concurrent;  // the candidates through it that lie on the ground, left to right
  std::vector<Track> tracks;    // left to right
  // The track the camera rides on: the one whose rails straddle the camera's own line
  // (the line through the vanishing point across the horizon), else the one nearest it.
  int reference = -1;
  // Each track next to the reference measured against its inner neighbour, outwards on
  // both sides: pairs[k].right == pairs[k].left + 1, left to right.
  std::vector<TrackPair> pairs;
  // The roll (gauge_tilt_deg) of every pair of tracks with equal gauges that holds the
  // reference, chosen or not, with the half-width of the rolls about it at which the two
  // tracks' widths (Track::width) still agree within the prior's width tolerance: narrow
  // for tracks far apart, wide for near ones. Over many frames the true pairs' intervals
  // overlap at the camera's roll, the chance ones spread (learn_layout).
  struct Roll {
    double deg = 0.0, half_width_deg = 0.0;
  };
  std::vector<Roll> reference_rolls;
  // The widths of the candidate tracks that straddle the camera's line and have a partner:
  // over many frames they pile up at the camera's own track's width.
  std::vector<double> reference_widths;

  // The pair `choice` picks among those that hold the reference track: the left or the
  // right neighbour, or the nearer of the two, where `usable` (one per pair, empty: all)
  // prefers the usable one; nullptr if there is none.
  const TrackPair* reference_pair(PairChoice choice, const std::vector<bool>& usable = {}) const;
};

// What the frames before this one say: a camera fixed in a cab keeps its roll.
struct LayoutPrior {
  std::optional<double> roll_deg;  // TrackSelection::gauge_tilt_deg of the camera
  double roll_tolerance_deg = 0.75;
  std::optional<double> track_width;  // Track::width of the camera (with roll_deg)
  double width_tolerance = 0.1;       // relative
  // With track_width: how far the two tracks of a pair may differ in width, relative to the
  // narrower (RailMeterOptions::track_width_ratio_tolerance).
  double width_ratio_tolerance = 0.06;
};

// The point of the scene plane (homogeneous) through which the candidates with the most
// points pass, at least four of them on the ground: find_tracks' first step.
std::optional<model::Vec3> common_vanishing_point(std::span<const Rail> candidates,
                                                  const model::Normalization& normalization, double alpha,
                                                  const SelectionOptions& options);

// The tracks among the candidates. The common vanishing point is the one most of the
// candidates' points agree with (every pair's intersection tried, each candidate weighted
// by its points); the candidates through it that lie on the ground, ordered across, are
// paired into tracks (two lines with at most one other between them) wherever two such
// pairs give a distance in range with equal gauges (gauge_tilt_deg within max_roll_deg,
// or within the prior's tolerance of its roll; with the prior's track width, each track
// must have it too). A line without a partner rail (a kerb, a
// platform edge) is in no track. std::nullopt when no two tracks qualify.
std::optional<TrackLayout> find_tracks(std::span<const Rail> candidates, const model::Normalization& normalization,
                                       double alpha, const SelectionOptions& options, const LayoutPrior& prior = {});

// The widths (Track::width) of the selection's two tracks at the camera's roll, on the row
// through the rails' points; std::nullopt when the four lines do not meet in a finite point.
// Equal gauges on level ground give both the camera's track's width.
std::optional<std::array<double, 2>> track_widths(std::span<const Rail> rails, const TrackSelection& selection,
                                                  const model::Normalization& normalization, double alpha,
                                                  double roll_deg);

// Whether two tracks' widths (Track::width, track_widths) differ by at most `tolerance` of
// the narrower: one gauge at one depth and roll. The tracks of one frame are measured on one
// row, so what separates true neighbours is the roll's error and a neighbour lying lower or
// higher than the camera's track (width ~ 1/H); a kerb or a wall's foot in a rail's place,
// or a tracked rail slipped onto a line beside it, changes one width by a larger step.
bool same_widths(double a, double b, double tolerance);

// The four rails `chosen` sorted across the tracks (by where they cross a transversal
// through their centroid, perpendicular to the direction of the vanishing point) and
// measured: Eq. 28 with sigma, and their concurrency error.
TrackSelection measure_tracks(std::span<const Rail> rails, const std::array<int, 4>& chosen,
                              const model::Normalization& normalization, double alpha, double gauge_m);

}  // namespace divcam::rails
