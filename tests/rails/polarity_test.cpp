// Bright and dark rail heads (Polarity): the ridge detector tells the two kinds of strip
// apart, the rail meter measures against a rusty (dark) neighbour track, a polished head's
// dark side is its companion and never a rail, and with the camera's roll and track width
// known both tracks must have that width. learn_layout recovers both from a cab's frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>

#include "divcam/model/division.hpp"
#include "divcam/rails/rail_meter.hpp"
#include "divcam/synth/rails_scene.hpp"
#include "cab_scene.hpp"
#include "rail_fit.hpp"
#include "ridge_detector.hpp"
#include "track_selection.hpp"

namespace divcam::rails {
namespace {

using model::Vec2;
using model::Vec3;

constexpr double kAlpha = -0.2;

double deg(double radians) { return radians * 180.0 / std::numbers::pi; }

// ---------------------------------------------------------------------------------------
// The detector on drawn strips.

// A straight strip u = u0 + slope v of `width` pixels across and grey `level`.
struct Strip {
  double u0, slope, width, level;
  // Signed distance of a pixel position from the center line, across it.
  double offset(const Vec2& p) const { return (p.x() - u0 - slope * p.y()) / std::hypot(1.0, slope); }
};

// Mid-grey with the strips drawn by their area coverage (8 x 8 samples a pixel), then
// blurred by a Gaussian of 1 px like a lens.
cv::Mat draw(const std::vector<Strip>& strips, int width, int height) {
  constexpr double kBackground = 128.0;
  cv::Mat image(height, width, CV_32F);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      double sum = 0.0;
      for (int i = 0; i < 8; ++i)
        for (int j = 0; j < 8; ++j) {
          const Vec2 p(u - 0.5 + (i + 0.5) / 8.0, v - 0.5 + (j + 0.5) / 8.0);
          double grey = kBackground;
          for (const Strip& s : strips)
            if (std::abs(s.offset(p)) < 0.5 * s.width) grey = s.level;
          sum += grey;
        }
      image.at<float>(v, u) = static_cast<float>(sum / 64.0);
    }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.0);
  cv::Mat grey;
  image.convertTo(grey, CV_8U);
  return grey;
}

std::vector<RidgePoint> detect(const cv::Mat& grey, Polarity polarity) {
  RidgeOptions options;
  options.polarity = polarity;
  RidgeDetector detector(options);
  std::vector<RidgePoint> points;
  detector.detect(grey, cv::Mat(), points);
  return points;
}

// Every point of a bright strip says bright and lies on its center line, every point of a
// dark one says dark; the two are found along their whole length and nothing else is.
TEST(Polarity, EitherFindsBrightAndDarkStripsOnTheirCenterLines) {
  constexpr int kWidth = 320, kHeight = 240;
  const Strip bright{90.0, 0.12, 5.0, 188.0}, dark{210.0, -0.09, 5.0, 68.0};
  const cv::Mat grey = draw({bright, dark}, kWidth, kHeight);

  const std::vector<RidgePoint> points = detect(grey, Polarity::either);
  int on_bright = 0, on_dark = 0;
  for (const RidgePoint& p : points) {
    const double to_bright = bright.offset(p.pixel), to_dark = dark.offset(p.pixel);
    ASSERT_LT(std::min(std::abs(to_bright), std::abs(to_dark)), 1.0)
        << "a point off both strips at (" << p.pixel.x() << ", " << p.pixel.y() << ")";
    if (std::abs(to_bright) < std::abs(to_dark)) {
      ++on_bright;
      EXPECT_EQ(p.polarity, Polarity::bright) << "row " << p.pixel.y();
      EXPECT_LT(std::abs(to_bright), 0.3) << "row " << p.pixel.y();
      EXPECT_NEAR(p.width_px, bright.width, 1.0) << "row " << p.pixel.y();
    } else {
      ++on_dark;
      EXPECT_EQ(p.polarity, Polarity::dark) << "row " << p.pixel.y();
      EXPECT_LT(std::abs(to_dark), 0.3) << "row " << p.pixel.y();
      EXPECT_NEAR(p.width_px, dark.width, 1.0) << "row " << p.pixel.y();
    }
  }
  // About one point per row along each strip (an edgel per pixel of its edge).
  EXPECT_GT(on_bright, 0.8 * kHeight);
  EXPECT_GT(on_dark, 0.8 * kHeight);

  // One polarity alone: only its strip, with the same points as `either` gives it.
  const std::vector<RidgePoint> only_bright = detect(grey, Polarity::bright);
  const std::vector<RidgePoint> only_dark = detect(grey, Polarity::dark);
  for (const RidgePoint& p : only_bright) {
    EXPECT_EQ(p.polarity, Polarity::bright);
    EXPECT_LT(std::abs(bright.offset(p.pixel)), 0.3) << "row " << p.pixel.y();
  }
  for (const RidgePoint& p : only_dark) {
    EXPECT_EQ(p.polarity, Polarity::dark);
    EXPECT_LT(std::abs(dark.offset(p.pixel)), 0.3) << "row " << p.pixel.y();
  }
  EXPECT_EQ(static_cast<int>(only_bright.size()), on_bright);
  EXPECT_EQ(static_cast<int>(only_dark.size()), on_dark);
}

// ---------------------------------------------------------------------------------------
// Rendered cab scenes.

synth::Camera camera(int width, int height) { return cab_camera(width, height, kAlpha); }

synth::RailsRendering render(const synth::Camera& cam, const synth::RailsSpec& spec,
                             const synth::RailsView& view = synth::RailsView::cab(), const synth::RailsLook& look = {},
                             std::uint64_t seed = 11) {
  synth::Effects effects;
  effects.noise_sigma = 2.0;
  effects.seed = seed;
  return synth::render_rails(cam, spec, view, effects, {}, look);
}

synth::RailsSpec two_tracks(double gauge = 1.5) {
  synth::RailsSpec spec;
  spec.gauge = gauge;
  spec.tracks = {0.0, 4.5};
  return spec;
}

// The scene `standard` (two_tracks()) with the neighbour's rails rendered `scale` times
// the gauge apart, joined to the camera's track beyond the middle of the two tracks.
cv::Mat with_wider_neighbour(const synth::Camera& cam, const synth::RailsRendering& standard, double scale) {
  return join(standard.image, render(cam, two_tracks(1.5 * scale)).image, standard.truth, 2.25);
}

// Track::width of every track for a camera at height h above the heads, pitch p and yaw
// psi, on level ground: a row of the (roll-turned) scene plane at depth D below the
// vanishing point is the ground line at camera depth Z = c h / (D cos p) (the horizon lies
// at eta = -c tan p, Eq. 2), which crosses two rails a gauge apart g / cos psi apart,
// i.e. c g / (Z cos psi) apart on the scene plane: g cos p / (h cos psi) per unit depth.
double true_track_width(const synth::RailsTruth& truth) {
  const double h = truth.view.height - truth.spec.head_height;
  return truth.spec.gauge * std::cos(truth.view.pitch) / (h * std::cos(truth.view.yaw));
}

// The tilt (degrees, from the rows towards +v) of the horizon on the scene plane: the line
// of points xi with (xi, c) perpendicular to the world's up in the camera frame. On it the
// ground's transversals are parallel to the image plane, which is where the gauges are
// equal (TrackSelection::gauge_tilt_deg).
double horizon_tilt_deg(const synth::RailsTruth& truth) {
  const Vec3 up = truth.camera.pose.R * Vec3::UnitZ();
  Vec2 along(-up.y(), up.x());
  if (along.x() < 0.0) along = -along;
  return deg(std::atan2(along.y(), along.x()));
}

// The neighbour track's heads rusty: darker than the ballast by four fifths of what
// polished ones are brighter, and darker than their shaded sides (as dark as a polished rail's), so
// that the dark strip is the head alone, centered on the line the gauge refers to: the
// detector's walk from the ballast across the side ends at the side's edge with the head.
TEST(Polarity, TheMeterMeasuresAgainstARustyNeighbourTrack) {
  const synth::Camera cam = camera(1280, 720);
  const synth::RailsSpec spec = two_tracks();
  const synth::RailsRendering polished = render(cam, spec);
  synth::RailsLook rusty;
  rusty.rail_top = 0.08f;
  const synth::RailsRendering rust = render(cam, spec, synth::RailsView::cab(), rusty);
  // Between the camera's track (rails at x = +-0.75) and the neighbour's (3.75, 5.25).
  const cv::Mat image = join(polished.image, rust.image, polished.truth, 2.25);

  RailMeterOptions bright_only;
  bright_only.ridges.polarity = Polarity::bright;
  RailMeter bright_meter(cam.normalization(), kAlpha, bright_only);
  const Measurement without = bright_meter.measure(image);
  EXPECT_TRUE(!without.ok || std::abs(without.distance_m - 4.5) > 0.05)
      << "bright heads alone measure " << without.distance_m << " m: the rusty track is not rendered dark";

  // The candidates of either polarity hold both tracks: the camera's bright, the
  // neighbour's dark, 4.5 m apart (4.4997 m observed: within 1 cm, as polished tracks).
  RailMeter meter(cam.normalization(), kAlpha);
  const std::vector<Rail> lines = meter.lines(image);
  const auto layout = find_tracks(lines, cam.normalization(), kAlpha, {});
  ASSERT_TRUE(layout);
  ASSERT_EQ(layout->tracks.size(), 2u);
  ASSERT_EQ(layout->pairs.size(), 1u);
  EXPECT_NEAR(layout->pairs[0].selection.distance.distance, 4.5, 0.01);
  for (int side = 0; side < 2; ++side) {
    EXPECT_EQ(lines[static_cast<std::size_t>(layout->tracks[0].rails[side])].polarity, Polarity::bright);
    EXPECT_EQ(lines[static_cast<std::size_t>(layout->tracks[1].rails[side])].polarity, Polarity::dark);
  }

  // The meter measures that pair, not one of the bright candidates alone (the camera's two
  // rails and the strips of ballast between the neighbour's sleepers).
  const Measurement m = meter.measure(image);
  ASSERT_TRUE(m.ok) << "flags " << m.flags;
  EXPECT_NEAR(m.distance_m, 4.5, 0.01);
  ASSERT_EQ(m.rails.size(), 4u);
  EXPECT_EQ(m.rails[0].polarity, Polarity::bright);
  EXPECT_EQ(m.rails[1].polarity, Polarity::bright);
  EXPECT_EQ(m.rails[2].polarity, Polarity::dark) << "the neighbour on the right is rusty";
  EXPECT_EQ(m.rails[3].polarity, Polarity::dark);
  // A rusty head's dark strip takes in the head's side (darker than the ballast too), so its
  // center line sits off the head's by part of the side's width (4.2e-3 seen on the near
  // parts the meter fits where the heads image at least 2 px wide); Eq. 28 moves by less
  // than the centimetre checked above.
  for (int k = 0; k < 4; ++k) {
    const Vec3 truth = polished.truth.rails[static_cast<std::size_t>(k)].center.scene_line.normalized();
    const Vec3 fitted = m.rails[static_cast<std::size_t>(k)].line.normalized();
    EXPECT_LT(std::min((fitted - truth).norm(), (fitted + truth).norm()), k < 2 ? 2e-3 : 5e-3) << "rail " << k;
  }
}

// The rendered heads have dark sides beside them (the web in shadow): the meter measures
// the polished heads, never a side.
TEST(Polarity, APolishedHeadsDarkSideIsNeitherItsRailNorItsPartner) {
  const synth::Camera cam = camera(1280, 720);
  synth::RailsSpec spec;
  spec.tracks = {-4.7, 0.0, 4.5};
  const synth::RailsRendering scene = render(cam, spec);
  RailMeter meter(cam.normalization(), kAlpha);
  const Measurement m = meter.measure(scene.image);
  ASSERT_TRUE(m.ok) << "flags " << m.flags;
  EXPECT_NEAR(m.distance_m, 4.5, 0.01);
  ASSERT_EQ(m.rails.size(), 4u);
  for (const Rail& rail : m.rails) EXPECT_EQ(rail.polarity, Polarity::bright);
  for (const Rail& rail : m.other_rails) EXPECT_EQ(rail.polarity, Polarity::bright);

  // The candidates hold the sides as dark lines; the tracks from all of them are those of
  // the bright ones alone.
  const std::vector<Rail> all = meter.lines(scene.image);
  std::vector<Rail> bright;
  for (const Rail& rail : all)
    if (rail.polarity == Polarity::bright) bright.push_back(rail);
  ASSERT_LT(bright.size(), all.size()) << "no dark line found beside the heads";
  const auto with = find_tracks(all, cam.normalization(), kAlpha, {});
  const auto without = find_tracks(bright, cam.normalization(), kAlpha, {});
  ASSERT_TRUE(with && without);
  ASSERT_EQ(with->tracks.size(), 3u);
  ASSERT_EQ(with->tracks.size(), without->tracks.size());
  EXPECT_EQ(with->reference, without->reference);
  for (std::size_t t = 0; t < with->tracks.size(); ++t)
    for (int side = 0; side < 2; ++side) {
      const Rail& a = all[static_cast<std::size_t>(with->tracks[t].rails[side])];
      const Rail& b = bright[static_cast<std::size_t>(without->tracks[t].rails[side])];
      EXPECT_EQ(a.polarity, Polarity::bright) << "track " << t;
      EXPECT_TRUE(a.line.isApprox(b.line)) << "track " << t << " side " << side;
    }
  ASSERT_EQ(with->pairs.size(), without->pairs.size());
  for (std::size_t k = 0; k < with->pairs.size(); ++k)
    EXPECT_DOUBLE_EQ(with->pairs[k].selection.distance.distance, without->pairs[k].selection.distance.distance);
}

// ---------------------------------------------------------------------------------------
// The model's exact geometry: ridge points on the distorted images (Eq. 6) of ground lines
// seen by the cab camera.

const model::Normalization kNorm(1280, 720);

// Ridge points on the distorted image of the scene line l (Eq. 6), inside the image and
// below `min_row`, with their normals from the gradient of P(x) = l . (x, 1 + alpha x^2)
// and Gaussian position noise along the normal.
std::vector<RidgePoint> points_on(const Vec3& line, double alpha, double min_row, Polarity polarity,
                                  std::mt19937_64& rng) {
  const model::DivisionModel lens(alpha);
  std::normal_distribution<double> noise(0.0, 0.2);
  const Vec2 normal = line.head<2>().normalized();
  const Vec2 foot = -line.z() / line.head<2>().norm() * normal;
  const Vec2 along(-normal.y(), normal.x());
  std::vector<RidgePoint> points;
  for (double t = -3.0; t <= 3.0; t += 0.002) {
    const auto x = lens.distort(foot + t * along);
    if (!x) continue;
    const Vec2 pixel = kNorm.to_pixel(*x);
    if (pixel.x() < 0 || pixel.y() < min_row || pixel.x() > 1279 || pixel.y() > 719) continue;
    const Vec2 gradient = (line.head<2>() + 2.0 * alpha * line.z() * *x).normalized();
    points.push_back({pixel + noise(rng) * gradient, gradient, 4.0f, 50.0f, polarity});
  }
  return points;
}

// A ground line along the tracks at (x, z), fitted from its points (`repeat` copies of
// each: more support).
struct GroundLine {
  double x, z;
  Polarity polarity = Polarity::bright;
  int repeat = 1;
};

std::vector<Rail> candidates(const synth::RailsTruth& truth, const std::vector<GroundLine>& lines,
                             std::mt19937_64& rng) {
  RailFitter fitter(kNorm, kAlpha);
  std::vector<Rail> out;
  const double min_row = truth.vanishing_point_px->y() + 5.0;  // the ground only
  for (const GroundLine& g : lines) {
    const Vec3 line = synth::image_line(truth.camera, Vec3(g.x, 0.0, g.z), Vec3(g.x, 50.0, g.z)).scene_line;
    std::vector<RidgePoint> points = points_on(line, kAlpha, min_row, g.polarity, rng);
    const std::size_t n = points.size();
    for (int r = 1; r < g.repeat; ++r) points.insert(points.end(), points.begin(), points.begin() + static_cast<long>(n));
    auto rail = fitter.refine(line, points, fitter.normalize(points));
    EXPECT_TRUE(rail) << "x = " << g.x;
    if (!rail) continue;
    rail->polarity = g.polarity;
    out.push_back(std::move(*rail));
  }
  return out;
}

std::vector<GroundLine> rails_of(const synth::RailsSpec& spec) {
  std::vector<GroundLine> lines;
  const int count = 2 * static_cast<int>(spec.track_x().size());
  for (int k = 0; k < count; ++k) lines.push_back({spec.rail_x(k), spec.head_height});
  return lines;
}

// A dark line a few percent of the gauge beside any rail, inside or outside and with
// twice the rail's support, leaves the tracks and their distances as they are.
TEST(Polarity, ADarkCompanionBesideARailLeavesTheTracks) {
  std::mt19937_64 rng(21);
  synth::RailsSpec spec;
  spec.tracks = {-4.7, 0.0, 4.5};
  const synth::RailsTruth truth = synth::rails_truth(camera(1280, 720), spec, synth::RailsView::cab());
  const std::vector<GroundLine> rails = rails_of(spec);
  const std::vector<Rail> base = candidates(truth, rails, rng);
  ASSERT_EQ(base.size(), 6u);
  const auto expected = find_tracks(base, kNorm, kAlpha, {});
  ASSERT_TRUE(expected);
  ASSERT_EQ(expected->tracks.size(), 3u);
  ASSERT_EQ(expected->pairs.size(), 2u);
  EXPECT_NEAR(expected->pairs[0].selection.distance.distance, 4.7, 0.005);
  EXPECT_NEAR(expected->pairs[1].selection.distance.distance, 4.5, 0.005);
  for (std::size_t k = 0; k < rails.size(); ++k)
    for (const double beside : {-0.1, 0.1}) {  // 7 % of the gauge, a web's height below the head
      std::vector<Rail> with = base;
      const std::vector<Rail> dark =
          candidates(truth, {{rails[k].x + beside, 0.08, Polarity::dark, 2}}, rng);
      ASSERT_EQ(dark.size(), 1u);
      with.push_back(dark[0]);
      const auto layout = find_tracks(with, kNorm, kAlpha, {});
      ASSERT_TRUE(layout) << "rail " << k << " beside " << beside;
      ASSERT_EQ(layout->tracks.size(), expected->tracks.size()) << "rail " << k << " beside " << beside;
      EXPECT_EQ(layout->reference, expected->reference) << "rail " << k << " beside " << beside;
      for (std::size_t t = 0; t < layout->tracks.size(); ++t)
        EXPECT_EQ(layout->tracks[t].rails, expected->tracks[t].rails) << "rail " << k << " beside " << beside;
      ASSERT_EQ(layout->pairs.size(), expected->pairs.size()) << "rail " << k << " beside " << beside;
      for (std::size_t p = 0; p < layout->pairs.size(); ++p)
        EXPECT_DOUBLE_EQ(layout->pairs[p].selection.distance.distance, expected->pairs[p].selection.distance.distance)
            << "rail " << k << " beside " << beside;
    }
}

// track_widths() gives a selection's tracks the widths find_tracks gives them, and both are
// the true width g cos p / (h cos psi), at the camera's roll. The two agree to 0.1 % (far
// inside the 15 % the widths are tested with): find_tracks measures from the vanishing
// point of all the candidates, track_widths from the four lines' own, and fitted lines
// meet only within their noise.
TEST(Polarity, TrackWidthsAreThoseOfFindTracksAndTheTruth) {
  std::mt19937_64 rng(22);
  synth::RailsSpec spec;
  spec.tracks = {-4.7, 0.0, 4.5};
  for (const double roll_deg : {0.0, 1.5}) {
    synth::RailsView view = synth::RailsView::cab();
    view.roll = roll_deg * std::numbers::pi / 180.0;
    const synth::RailsTruth truth = synth::rails_truth(camera(1280, 720), spec, view);
    const std::vector<Rail> lines = candidates(truth, rails_of(spec), rng);
    const double roll = horizon_tilt_deg(truth);
    EXPECT_NEAR(std::abs(roll), roll_deg, 0.05) << "a roll about the optical axis turns the horizon as much";
    const auto layout = find_tracks(lines, kNorm, kAlpha, {}, LayoutPrior{roll, 0.75, std::nullopt, 0.15});
    ASSERT_TRUE(layout) << "roll " << roll_deg;
    ASSERT_EQ(layout->tracks.size(), 3u) << "roll " << roll_deg;
    ASSERT_EQ(layout->pairs.size(), 2u) << "roll " << roll_deg;
    const double width = true_track_width(truth);
    for (const Track& track : layout->tracks) EXPECT_NEAR(track.width, width, 0.002 * width) << "roll " << roll_deg;
    for (const TrackPair& pair : layout->pairs) {
      ASSERT_TRUE(pair.selection.gauge_tilt_deg);
      EXPECT_NEAR(*pair.selection.gauge_tilt_deg, roll, 0.1) << "the gauges are equal along the horizon";
      const auto widths = track_widths(lines, pair.selection, kNorm, kAlpha, roll);
      ASSERT_TRUE(widths);
      EXPECT_NEAR((*widths)[0], layout->tracks[static_cast<std::size_t>(pair.left)].width, 1e-3 * width);
      EXPECT_NEAR((*widths)[1], layout->tracks[static_cast<std::size_t>(pair.right)].width, 1e-3 * width);
    }
  }
}

// Two tracks whose rails are exact lines, the neighbour's gauge `scale` times the
// camera's. With the roll and a track width as the prior, find_tracks pairs them only
// while each track's width is within the width tolerance of the prior's, and the two
// widths within the ratio tolerance of each other.
TEST(Polarity, WithTheRollAndTrackWidthKnownEqualGaugesAreEqualWidths) {
  std::mt19937_64 rng(23);
  const synth::RailsSpec spec = two_tracks();
  const synth::RailsTruth truth = synth::rails_truth(camera(1280, 720), spec, synth::RailsView::cab());
  const double width = true_track_width(truth);
  auto lines_for = [&](double scale) {
    const double half = 0.5 * spec.gauge * scale;
    return candidates(truth, {{-0.75, 0.16}, {0.75, 0.16}, {4.5 - half, 0.16}, {4.5 + half, 0.16}}, rng);
  };
  // The number of pairs found; where there is one, the neighbour's width in the camera's
  // lateral units is `scale` times the camera's track's.
  auto pairs = [&](const std::vector<Rail>& lines, const LayoutPrior& prior, double scale = 1.0) {
    const auto layout = find_tracks(lines, kNorm, kAlpha, {}, prior);
    if (!layout) return 0u;
    EXPECT_EQ(layout->tracks.size(), 2u);
    if (layout->tracks.size() == 2u) {
      EXPECT_NEAR(layout->tracks[1].width, scale * width, 0.002 * scale * width);
    }
    return static_cast<unsigned>(layout->pairs.size());
  };
  // Both tracks of the standard gauge, the prior's width off by `off`: the width tolerance.
  const std::vector<Rail> equal = lines_for(1.0);
  ASSERT_EQ(equal.size(), 4u);
  for (const double off : {1.0, 1.1, 0.9, 1.25, 0.75}) {
    const LayoutPrior prior{horizon_tilt_deg(truth), 0.75, off * width, 0.15, 0.06};
    EXPECT_EQ(pairs(equal, prior), std::abs(1.0 - 1.0 / off) <= 0.15 ? 1u : 0u) << "prior width x " << off;
  }
  // The prior's width right, the neighbour's gauge `scale` times the camera's: every one
  // within the width tolerance, only those within 6 % of one width pass.
  const LayoutPrior prior{horizon_tilt_deg(truth), 0.75, width, 0.15, 0.06};
  for (const double scale : {1.04, 0.96, 1.08, 0.92, 1.12}) {
    const std::vector<Rail> lines = lines_for(scale);
    ASSERT_EQ(lines.size(), 4u);
    const bool same = std::max(scale, 1.0) / std::min(scale, 1.0) - 1.0 <= 0.06;
    EXPECT_EQ(pairs(lines, prior, scale), same ? 1u : 0u) << "scale " << scale;
    if (!same) {
      // The same four lines pass with a ratio tolerance beyond their ratio.
      LayoutPrior loose = prior;
      loose.width_ratio_tolerance = 0.15;
      EXPECT_EQ(pairs(lines, loose, scale), 1u) << "scale " << scale;
    }
  }
}

// The same on rendered scenes through the meter: the neighbour's rails rendered with a
// gauge 4 %, 10 % or 25 % wider (joined beyond the middle of the two tracks to the camera's
// track of the standard gauge), with the roll and the camera's track width given. 4 %
// passes (and measures the distance that Eq. 28 gives for equal gauges, not the truth);
// 10 % is within the width tolerance of 15 % but not within the ratio tolerance of 6 %,
// 25 % within neither: no distance.
TEST(Polarity, TheMeterRejectsANeighbourOfAnotherWidth) {
  const synth::Camera cam = camera(640, 360);
  const synth::RailsRendering standard = render(cam, two_tracks());
  RailMeterOptions options;
  options.roll_deg = horizon_tilt_deg(standard.truth);
  options.track_width = true_track_width(standard.truth);
  {
    RailMeter meter(cam.normalization(), kAlpha, options);
    const Measurement m = meter.measure(standard.image);
    ASSERT_TRUE(m.ok) << "equal gauges: flags " << m.flags;
    EXPECT_NEAR(m.distance_m, 4.5, 0.02);
    // The widths the test compares, reported with the pair.
    const auto& widths = m.pairs[static_cast<std::size_t>(m.measured_pair)].track_widths;
    ASSERT_TRUE(widths);
    for (const double width : *widths) EXPECT_NEAR(width, *options.track_width, 0.005 * *options.track_width);
    // Without a roll there are no lateral units to give them in.
    RailMeter no_roll(cam.normalization(), kAlpha);
    const Measurement first = no_roll.measure(standard.image);
    ASSERT_FALSE(first.pairs.empty());
    EXPECT_FALSE(first.pairs.front().track_widths);
  }
  for (const double scale : {1.04, 1.1, 1.25}) {
    const cv::Mat image = with_wider_neighbour(cam, standard, scale);
    RailMeter meter(cam.normalization(), kAlpha, options);
    const Measurement m = meter.measure(image);
    if (scale < 1.06) {
      EXPECT_TRUE(m.ok) << "scale " << scale << ": flags " << m.flags;
      const auto& widths = m.pairs[static_cast<std::size_t>(m.measured_pair)].track_widths;
      ASSERT_TRUE(widths);
      EXPECT_NEAR(std::max((*widths)[0], (*widths)[1]) / std::min((*widths)[0], (*widths)[1]), scale, 0.01);
    } else {
      EXPECT_FALSE(m.ok) << "scale " << scale << ": d = " << m.distance_m;
      for (const PairMeasurement& pair : m.pairs) EXPECT_FALSE(pair.ok) << "scale " << scale;
      EXPECT_TRUE(m.pairs.empty() || (m.flags & kUnequalGauges)) << "scale " << scale << ": flags " << m.flags;
    }
    if (scale < 1.15) {
      // With a ratio tolerance of 15 %, within the width tolerance: a distance.
      RailMeterOptions loose = options;
      loose.track_width_ratio_tolerance = 0.15;
      RailMeter by_width(cam.normalization(), kAlpha, loose);
      EXPECT_TRUE(by_width.measure(image).ok) << "scale " << scale;
    }
  }
}

// The same test on a tracked pair: the frame after one of equal gauges has the
// neighbour's rails 10 % wider apart, close enough for its rails to be followed in their
// bands. With the roll and track width given, that tracked pair gives no distance (and
// the full search that follows refuses it too); with a ratio tolerance of 15 % it is
// followed and measured.
TEST(Polarity, ATrackedPairOfUnequalWidthsGivesNoDistance) {
  const synth::Camera cam = camera(640, 360);
  const synth::RailsRendering standard = render(cam, two_tracks());
  const cv::Mat unequal = with_wider_neighbour(cam, standard, 1.1);
  RailMeterOptions options;
  options.roll_deg = horizon_tilt_deg(standard.truth);
  options.track_width = true_track_width(standard.truth);
  auto second_frame = [&](const RailMeterOptions& o) {
    RailMeter meter(cam.normalization(), kAlpha, o);
    EXPECT_TRUE(meter.measure(standard.image).ok);
    return meter.measure(unequal);
  };
  const Measurement refused = second_frame(options);
  EXPECT_FALSE(refused.ok) << "tracked " << refused.tracked << ", d " << refused.distance_m;
  RailMeterOptions loose = options;
  loose.track_width_ratio_tolerance = 0.15;
  const Measurement followed = second_frame(loose);
  ASSERT_TRUE(followed.ok) << "flags " << flag_text(followed.flags);
  EXPECT_TRUE(followed.tracked);
  const auto& widths = followed.pairs[static_cast<std::size_t>(followed.measured_pair)].track_widths;
  ASSERT_TRUE(widths);
  EXPECT_NEAR((*widths)[1] / (*widths)[0], 1.1, 0.01);
}

// Before a roll is known (a stream's first frames), a tracked frame is held to what the
// full search asks of four rails without priors: equal gauges on a transversal at most
// max_roll_deg off the rows. The neighbour rendered 10 % wider implies a roll beyond a
// max_roll_deg set between its implied roll and the standard scene's.
TEST(Polarity, BeforeARollIsKnownATrackedFrameNeedsEqualGaugesWithinTheLargestRoll) {
  const synth::Camera cam = camera(640, 360);
  const synth::RailsRendering standard = render(cam, two_tracks());
  const cv::Mat image = with_wider_neighbour(cam, standard, 1.1);
  RailMeterOptions probe;
  probe.selection.max_roll_deg = 90.0;
  probe.track = false;
  RailMeter probe_meter(cam.normalization(), kAlpha, probe);
  const Measurement equal = probe_meter.measure(standard.image), unequal = probe_meter.measure(image);
  ASSERT_TRUE(equal.ok && equal.gauge_tilt_deg) << "flags " << equal.flags;
  ASSERT_TRUE(unequal.ok && unequal.gauge_tilt_deg) << "flags " << unequal.flags;
  const double level = std::abs(*equal.gauge_tilt_deg), tilted = std::abs(*unequal.gauge_tilt_deg);
  ASSERT_GT(tilted, level + 0.5) << "the wider neighbour turns the equal-gauge transversal";

  RailMeterOptions options;
  options.selection.max_roll_deg = 0.5 * (level + tilted);
  options.roll_prior_frames = 1000;  // no roll is learnt over these frames
  RailMeter full_search(cam.normalization(), kAlpha, [&] {
    RailMeterOptions untracked = options;
    untracked.track = false;
    return untracked;
  }());
  EXPECT_FALSE(full_search.measure(image).ok) << "the full search refuses the wider neighbour";
  RailMeter meter(cam.normalization(), kAlpha, options);
  ASSERT_TRUE(meter.measure(standard.image).ok);
  const Measurement m = meter.measure(image);
  EXPECT_FALSE(m.ok) << "tracked " << m.tracked << ", gauge tilt " << m.gauge_tilt_deg.value_or(-1.0) << " deg, d "
                     << m.distance_m;
}

// A camera rolled by 1.5 degrees in a cab: learn_layout's roll is the horizon's tilt and
// its track width the camera's track's, both in agreement with find_tracks on each frame.
TEST(Polarity, LearnLayoutFindsTheCabsRollAndTrackWidth) {
  const synth::Camera cam = camera(640, 360);
  synth::RailsSpec spec;
  spec.tracks = {-4.7, 0.0, 4.5};
  std::vector<cv::Mat> frames;
  synth::RailsTruth truth;
  for (int k = 0; k < 4; ++k) {
    synth::RailsView view = synth::RailsView::cab();
    view.roll = 1.5 * std::numbers::pi / 180.0;
    view.along = 0.37 * k;  // the sleepers move by
    synth::RailsRendering r = render(cam, spec, view, {}, 31 + static_cast<std::uint64_t>(k));
    frames.push_back(r.image);
    truth = r.truth;
  }
  const double roll = horizon_tilt_deg(truth), width = true_track_width(truth);
  const LearntLayout learnt = learn_layout(frames, cam.normalization(), kAlpha, {});
  ASSERT_TRUE(learnt.roll_deg);
  EXPECT_NEAR(*learnt.roll_deg, roll, 0.3);
  ASSERT_TRUE(learnt.track_width);
  EXPECT_NEAR(*learnt.track_width, width, 0.02 * width);

  RailMeter meter(cam.normalization(), kAlpha);
  for (const cv::Mat& frame : frames) {
    const auto layout = find_tracks(meter.lines(frame), cam.normalization(), kAlpha, {},
                                    LayoutPrior{learnt.roll_deg, 0.75, std::nullopt, 0.15});
    ASSERT_TRUE(layout);
    ASSERT_GE(layout->reference, 0);
    EXPECT_NEAR(layout->tracks[static_cast<std::size_t>(layout->reference)].width, *learnt.track_width,
                0.02 * *learnt.track_width);
  }

  // Measured with what was learnt.
  RailMeterOptions options;
  options.roll_deg = learnt.roll_deg;
  options.track_width = learnt.track_width;
  RailMeter prior_meter(cam.normalization(), kAlpha, options);
  const Measurement m = prior_meter.measure(frames[0]);
  ASSERT_TRUE(m.ok) << "flags " << m.flags;
  EXPECT_NEAR(m.distance_m, 4.5, 0.03);
}

// What a real cab adds to the equal-width check: the body sways on its springs (the
// frame's roll off the learnt one) and the camera blurs, adds noise and compresses. The
// roll and track width learnt from four frames of three tracks rendered at a 1.5 degree
// roll; frames swayed by -0.5 to +1 degree, with 1.5 px blur, noise 4 and JPEG 75, keep
// equal widths within the 6 % ratio tolerance (the 4.5 m pair's widths part to 1.034 at
// -0.5 degree and 0.952 at +1) and measure the truth.
TEST(Polarity, EqualWidthsHoldThroughCabSwayAndCameraEffects) {
  const synth::Camera cam = camera(640, 360);
  synth::RailsSpec spec;
  spec.tracks = {-4.7, 0.0, 4.5};
  auto frame = [&](double roll_deg, double along, const synth::Effects& effects) {
    synth::RailsView view = synth::RailsView::cab();
    view.roll = roll_deg * std::numbers::pi / 180.0;
    view.along = along;
    return synth::render_rails(cam, spec, view, effects, {}, {});
  };
  synth::Effects clean;
  clean.noise_sigma = 2.0;
  std::vector<cv::Mat> learning;
  for (int k = 0; k < 4; ++k) {
    clean.seed = 41 + static_cast<std::uint64_t>(k);
    learning.push_back(frame(1.5, 0.37 * k, clean).image);
  }
  const LearntLayout learnt = learn_layout(learning, cam.normalization(), kAlpha, {});
  ASSERT_TRUE(learnt.roll_deg && learnt.track_width);
  RailMeterOptions options;
  options.roll_deg = learnt.roll_deg;
  options.track_width = learnt.track_width;
  options.track = false;  // each frame searched afresh: the check of find_tracks and of the flags
  RailMeter meter(cam.normalization(), kAlpha, options);
  synth::Effects camera_effects;
  camera_effects.blur_sigma = 1.5;
  camera_effects.noise_sigma = 4.0;
  camera_effects.jpeg_quality = 75;
  for (const double sway : {-0.5, -0.25, 0.25, 0.5, 1.0}) {
    camera_effects.seed = 7 + static_cast<std::uint64_t>(4.0 * (sway + 1.0));
    const synth::RailsRendering r = frame(1.5 + sway, 0.21, camera_effects);
    const Measurement m = meter.measure(r.image);
    ASSERT_TRUE(m.ok) << "sway " << sway << " deg: flags " << flag_text(m.flags);
    const PairMeasurement& measured = m.pairs[static_cast<std::size_t>(m.measured_pair)];
    const bool left_neighbour = measured.right_track == m.reference_track;
    EXPECT_NEAR(m.distance_m, left_neighbour ? 4.7 : 4.5, 0.05) << "sway " << sway;
    // Both neighbours within half a degree.
    if (std::abs(sway) <= 0.5) {
      EXPECT_EQ(m.pairs.size(), 2u) << "sway " << sway;
    }
    for (const PairMeasurement& pair : m.pairs)
      EXPECT_FALSE(pair.flags & kUnequalGauges) << "sway " << sway << ": tracks " << pair.left_track << ", "
                                                << pair.right_track;
  }
  // The tolerance's reach: a frame swayed by 1.5 degrees parts the widths beyond it and
  // gives no distance; it is their ratio that refuses it (a tolerance of 15 % measures it).
  camera_effects.seed = 19;
  const cv::Mat swayed = frame(1.5 + 1.5, 0.21, camera_effects).image;
  const Measurement beyond = meter.measure(swayed);
  EXPECT_FALSE(beyond.ok);
  EXPECT_TRUE(beyond.pairs.empty() || (beyond.flags & kUnequalGauges)) << "flags " << flag_text(beyond.flags);
  RailMeterOptions loose = options;
  loose.track_width_ratio_tolerance = 0.15;
  EXPECT_TRUE(RailMeter(cam.normalization(), kAlpha, loose).measure(swayed).ok);
}

}  // namespace
}  // namespace divcam::rails
