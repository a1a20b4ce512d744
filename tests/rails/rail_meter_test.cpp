// RailMeter on rendered scenes (synth's rails renderer with exact truth): the distance
// of Eq. 28 against the true track distance, tracking, the filter, flags and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>
#include <string>

#include "divcam/core/error.hpp"
#include "divcam/rails/measurement_json.hpp"
#include "divcam/rails/rail_meter.hpp"
#include "divcam/synth/rails_scene.hpp"
#include "cab_scene.hpp"
#include "temporal_filter.hpp"

namespace divcam::rails {
namespace {

struct Rendered {
  synth::Camera camera;
  synth::RailsRendering rendering;
};

Rendered render(double alpha, double distance, bool pole, std::uint64_t seed) {
  Rendered r;
  r.camera.lens = synth::DivisionLens{alpha};
  synth::RailsSpec spec;
  spec.track_distance = distance;
  synth::Effects effects;
  effects.noise_sigma = 2.0;
  effects.seed = seed;
  r.rendering = synth::render_rails(r.camera, spec, pole ? synth::RailsView::pole() : synth::RailsView::cab(), effects);
  return r;
}

// Two scenes rendered once for the whole suite (rendering dominates the run time).
const Rendered& cab_scene() {
  static const Rendered r = render(-0.27, 3.9, false, 5);
  return r;
}
const Rendered& pole_scene() {
  static const Rendered r = render(-0.08, 5.4, true, 6);
  return r;
}

double line_gap(const model::Vec3& a, const model::Vec3& b) {
  const model::Vec3 u = a.normalized(), v = b.normalized();
  return std::min((u - v).norm(), (u + v).norm());
}

void expect_true_rails(const Measurement& m, const Rendered& r) {
  ASSERT_EQ(m.rails.size(), 4u);
  for (int k = 0; k < 4; ++k)
    EXPECT_LT(line_gap(m.rails[k].line, r.rendering.truth.rails[k].center.scene_line), 2e-3) << "rail " << k;
}

TEST(RailMeter, CabViewEq28WithinOneCentimetre) {
  const Rendered& r = cab_scene();
  RailMeter meter(r.camera.normalization(), -0.27);
  const Measurement m = meter.measure(r.rendering.image);
  ASSERT_TRUE(m.ok) << "flags " << m.flags;
  EXPECT_NEAR(m.distance_m, 3.9, 0.01);
  EXPECT_GT(m.sigma_m, 0.0);
  EXPECT_LT(std::abs(m.distance_m - 3.9), 5.0 * m.sigma_m + 0.005) << "sigma describes the error";
  expect_true_rails(m, r);
  EXPECT_FALSE(m.tracked);
  // Parallel tracks keep their spacing from the near to the far end of the view.
  ASSERT_TRUE(m.spacing_change_m);
  EXPECT_LT(std::abs(*m.spacing_change_m), 0.02) << *m.spacing_change_m;
  EXPECT_EQ(to_json(m, 0, 0)["spacing_change_m"].get<double>(), *m.spacing_change_m);
}

TEST(RailMeter, PoleViewEq28WithinOneCentimetre) {
  const Rendered& r = pole_scene();
  RailMeter meter(r.camera.normalization(), -0.08);
  const Measurement m = meter.measure(r.rendering.image);
  ASSERT_TRUE(m.ok) << "flags " << m.flags;
  EXPECT_NEAR(m.distance_m, 5.4, 0.01);
  expect_true_rails(m, r);
}

// At 1280x720 the rails' many points make the fit's own covariance small (under 1 mm in
// d), while the far heads' ridge centers still lean 0.1-0.2 px away from the camera and
// move d by a few millimetres (thin_heads.hpp). sigma must cover that, and not by
// declaring everything uncertain: the same scenes at 640x368, with heads half as wide,
// are less certain.
TEST(RailMeter, SigmaCoversTheOffsetOfThinHeads) {
  for (const double distance : {3.5, 4.5}) {
    std::array<double, 2> sigmas{};
    for (const int scale : {1, 2}) {
      synth::Camera camera = cab_camera(1280 / scale, scale == 1 ? 720 : 368, -0.2);
      synth::RailsSpec spec;
      spec.track_distance = distance;
      synth::Effects effects;
      effects.noise_sigma = 2.0;
      effects.seed = 1;
      const cv::Mat image = synth::render_rails(camera, spec, synth::RailsView::cab(), effects).image;
      const Measurement m = RailMeter(camera.normalization(), -0.2).measure(image);
      const std::string what = std::to_string(camera.width) + " px wide, d " + std::to_string(distance);
      ASSERT_TRUE(m.ok) << what << ": " << flag_text(m.flags);
      EXPECT_NEAR(m.distance_m, distance, 0.01) << what;
      EXPECT_LT(std::abs(m.distance_m - distance), 2.0 * m.sigma_m) << what;
      sigmas[static_cast<std::size_t>(scale - 1)] = m.sigma_m;
    }
    EXPECT_LT(sigmas[0], 0.008) << "d " << distance;
    EXPECT_GT(sigmas[1], 1.5 * sigmas[0]) << "d " << distance;
  }
}

TEST(RailMeter, TracksTheRailsOfTheLastFrameAndFiltersTheDistance) {
  const Rendered& r = cab_scene();
  RailMeterOptions options;
  options.track_gap_frames = 3;
  RailMeter meter(r.camera.normalization(), -0.27, options);
  const Measurement first = meter.measure(r.rendering.image);
  ASSERT_TRUE(first.ok);
  const Measurement second = meter.measure(r.rendering.image);
  ASSERT_TRUE(second.ok);
  EXPECT_TRUE(second.tracked);
  EXPECT_NEAR(second.distance_m, first.distance_m, 1e-3) << "tracking measures the same rails";
  ASSERT_TRUE(second.filtered_distance_m);
  EXPECT_NEAR(*second.filtered_distance_m, 0.5 * (first.distance_m + second.distance_m), 1e-12);
  // Frames without tracks (a shadow, a flash): the filter keeps its value, and the rails are
  // looked for where they were for up to track_gap_frames frames in a row, then by a full search.
  const cv::Mat empty(r.rendering.image.size(), CV_8UC1, cv::Scalar(90));
  std::optional<double> filtered = second.filtered_distance_m;
  for (const std::size_t gap : {options.track_gap_frames, options.track_gap_frames + 1}) {
    for (std::size_t k = 0; k < gap; ++k) {
      const Measurement lost = meter.measure(empty);
      EXPECT_FALSE(lost.ok);
      EXPECT_TRUE(lost.flags & kFewerThanFourRails);
      EXPECT_EQ(lost.filtered_distance_m, filtered);
    }
    const Measurement back = meter.measure(r.rendering.image);
    filtered = back.filtered_distance_m;
    ASSERT_TRUE(back.ok) << "after " << gap << " frames without tracks";
    EXPECT_NEAR(back.distance_m, first.distance_m, 1e-3);
    EXPECT_EQ(back.tracked, gap <= options.track_gap_frames) << "after " << gap << " frames without tracks";
  }
}

// Heads that fade to a contrast the full search misses (a polished top barely brighter
// than the ballast, no dark side to lift it) are still found in the bands about the rails
// of the last frame, which ask half the full search's gradient of their edges.
TEST(RailMeter, TrackedRailsHoldThroughHeadsTooFaintForTheFullSearch) {
  const synth::Camera cam = cab_camera(640, 368, -0.2);
  synth::RailsSpec spec;
  spec.tracks = {0.0, 4.5};
  const synth::Effects effects = camera_effects(1.5, 3.0, 80, 11);
  synth::RailsLook faint;
  faint.rail_top = 0.57f;
  faint.rail_side = faint.ballast;
  const cv::Mat clear = synth::render_rails(cam, spec, synth::RailsView::cab(), effects).image;
  const cv::Mat faded = synth::render_rails(cam, spec, synth::RailsView::cab(), effects, {}, faint).image;

  const Measurement alone = RailMeter(cam.normalization(), -0.2).measure(faded);
  ASSERT_FALSE(alone.ok) << "the full search alone measures the faded frame: the test shows nothing";
  EXPECT_TRUE(alone.flags & kFewerThanFourRails) << flag_text(alone.flags);

  RailMeter meter(cam.normalization(), -0.2);
  const Measurement first = meter.measure(clear);
  ASSERT_TRUE(first.ok) << flag_text(first.flags);
  EXPECT_NEAR(first.distance_m, 4.5, 0.03);
  for (int frame = 1; frame <= 3; ++frame) {
    const Measurement m = meter.measure(faded);
    ASSERT_TRUE(m.ok) << "faded frame " << frame << ": " << flag_text(m.flags);
    EXPECT_TRUE(m.tracked);
    EXPECT_NEAR(m.distance_m, 4.5, 0.03) << "faded frame " << frame;
    EXPECT_LT(std::abs(m.distance_m - 4.5), 3.0 * m.sigma_m + 0.005) << "sigma describes the error";
  }
}

// A cab camera at 90 km/h with its shutter open 1/50 s: the ground streams 0.5 m away from
// the vanishing point during each frame, so the sleepers wash out (their spacing is 0.6 m)
// while the rails, which run along the drive, stay sharp across.
TEST(RailMeter, MeasuresThroughTheBlurOfTheDrive) {
  const synth::Camera cam = cab_camera(640, 368, -0.2);
  synth::RailsSpec spec;
  spec.tracks = {0.0, 4.5};
  synth::Effects effects = camera_effects(1.0, 2.0, 80);
  synth::RailsView view = synth::RailsView::cab();
  view.shutter_travel = 25.0 / 50.0;
  synth::RenderOptions options;
  options.supersampling = 2;  // the 20 positions of the drive sample each pixel too
  RailMeter meter(cam.normalization(), -0.2);
  for (int frame = 0; frame < 2; ++frame) {
    effects.seed = 30 + frame;
    const Measurement m = meter.measure(synth::render_rails(cam, spec, view, effects, options).image);
    ASSERT_TRUE(m.ok) << "frame " << frame << ": " << flag_text(m.flags);
    EXPECT_EQ(m.tracked, frame > 0) << "frame " << frame;
    EXPECT_NEAR(m.distance_m, 4.5, 0.01) << "frame " << frame;
    EXPECT_LT(std::abs(m.distance_m - 4.5), 3.0 * m.sigma_m) << "frame " << frame;
    view.along += 25.0 / 30.0;  // at 30 frames per second
  }
}

TEST(RailMeter, HintsSelectTheHintedRails) {
  const Rendered& r = pole_scene();
  RailMeterOptions options;
  const auto& truth = r.rendering.truth;
  for (int k = 0; k < 4; ++k) {
    // A point 3 px off each true rail at 0.6 of the image height, the crossing of the
    // row with the true arc found by bisection.
    RailHint hint;
    const model::Vec3& l = truth.rails[k].center.scene_line;
    const model::Normalization norm = r.camera.normalization();
    const double alpha = -0.08;
    const double row = 0.6 * 720;
    double lo = 0, hi = 1279;
    auto value = [&](double u) {
      const model::Vec2 x = norm.to_normalized({u, row});
      return l.dot(model::Vec3(x.x(), x.y(), 1.0 + alpha * x.squaredNorm()));
    };
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (value(lo) * value(mid) <= 0 ? hi : lo) = mid;
    }
    hint.points.emplace_back(lo + 3.0, row);
    options.rails.push_back(hint);
  }
  std::swap(options.rails[0], options.rails[2]);  // any order
  RailMeter meter(r.camera.normalization(), -0.08, options);
  const Measurement m = meter.measure(r.rendering.image);
  ASSERT_TRUE(m.ok);
  expect_true_rails(m, r);
  EXPECT_NEAR(m.distance_m, 5.4, 0.01);
}

TEST(RailMeter, NoiseOnlyFramesGiveFlagsNotNumbers) {
  RailMeter meter(model::Normalization(640, 360), -0.2);
  for (int trial = 0; trial < 40; ++trial) {
    cv::Mat noise(360, 640, CV_8UC1);
    cv::RNG rng(static_cast<std::uint64_t>(trial) + 1);
    if (trial < 4)
      rng.fill(noise, cv::RNG::NORMAL, 100, 30 + 20 * trial);
    else
      rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
    const Measurement m = meter.measure(noise);
    // Chance alignments of noise are sparse along their arcs (RailFitOptions::min_points_per_px).
    EXPECT_FALSE(m.ok) << "trial " << trial << ": d = " << m.distance_m << " from noise";
    EXPECT_NE(m.flags, 0u);
    EXPECT_TRUE(std::isfinite(m.distance_m));
    EXPECT_TRUE(std::isfinite(m.sigma_m));
    const auto json = to_json(m, trial, 0);
    EXPECT_EQ(json["ok"].get<bool>(), m.ok);
    if (!m.ok) {
      EXPECT_TRUE(json["track_distance_m"].is_null());
    }
  }
}

TEST(RailMeter, FlagTextJoinsTheSetFlagsNamesInFlagOrder) {
  EXPECT_EQ(flag_text(0), "");
  EXPECT_EQ(flag_text(kNoSleepers), "no_sleepers");
  EXPECT_EQ(flag_text(kLowContrast | kFewerThanFourRails), "fewer_than_four_rails, low_contrast");
  EXPECT_EQ(flag_text(kOutOfRange | kSigmaTooLarge | kNotConcurrent), "not_concurrent, sigma_too_large, out_of_range");
  EXPECT_EQ(flag_text(kNotParallel | kCurved), "curved, not_parallel");
}

TEST(RailMeter, RejectsBadFramesAndOptionsWithAClearError) {
  RailMeter meter(model::Normalization(640, 360), -0.2);
  EXPECT_THROW(meter.measure(cv::Mat(360, 640, CV_8UC3)), Error);
  EXPECT_THROW(meter.measure(cv::Mat(100, 100, CV_8UC1)), Error);
  EXPECT_THROW(RailMeter(model::Normalization(640, 360), -1.5), Error) << "corners beyond C_alpha";
  RailMeterOptions three_hints;
  three_hints.rails.resize(3, RailHint{{{1.0, 2.0}}});
  EXPECT_THROW(RailMeter(model::Normalization(640, 360), -0.2, three_hints), Error);
  RailMeterOptions bad_gauge;
  bad_gauge.selection.gauge_m = 0.0;
  EXPECT_THROW(RailMeter(model::Normalization(640, 360), -0.2, bad_gauge), Error);
  RailMeterOptions width_without_roll;  // a width is measured on the transversal of one roll
  width_without_roll.track_width = 0.5;
  const auto problem = check_options(width_without_roll);
  ASSERT_TRUE(problem);
  EXPECT_EQ(problem->option, "track_width");
  EXPECT_THROW(RailMeter(model::Normalization(640, 360), -0.2, width_without_roll), Error);
  width_without_roll.roll_deg = 0.0;
  EXPECT_FALSE(check_options(width_without_roll));
  RailMeterOptions no_ratio;
  no_ratio.track_width_ratio_tolerance = 0.0;
  const auto ratio_problem = check_options(no_ratio);
  ASSERT_TRUE(ratio_problem);
  EXPECT_EQ(ratio_problem->option, "track_width_ratio_tolerance");
  try {
    meter.measure(cv::Mat(100, 100, CV_8UC1));
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("640x360"), std::string::npos) << e.what();
  }
}

TEST(MedianFilter, IsTheMedianOfTheWindowAndIgnoresOneOutlier) {
  std::mt19937_64 rng(8);
  std::normal_distribution<double> value(4.5, 0.01);
  MedianFilter filter(5);
  std::vector<double> window;
  for (int i = 0; i < 50; ++i) {
    const double v = i == 20 ? 100.0 : value(rng);
    window.push_back(v);
    if (window.size() > 5) window.erase(window.begin());
    std::vector<double> sorted = window;
    std::sort(sorted.begin(), sorted.end());
    const double expected = sorted.size() % 2 ? sorted[sorted.size() / 2]
                                              : 0.5 * (sorted[sorted.size() / 2 - 1] + sorted[sorted.size() / 2]);
    EXPECT_DOUBLE_EQ(filter.add(v), expected);
    if (i >= 4) {
      EXPECT_NEAR(*filter.value(), 4.5, 0.05) << "one outlier in five does not move the median";
    }
  }
  EXPECT_THROW(filter.add(std::nan("")), Error);
  EXPECT_THROW(MedianFilter(0), Error);
}

}  // namespace
}  // namespace divcam::rails
