// The rail meter on a real frame: ../shared/data/real/pilsen_tram_frame_0019880.png, a
// tram's forward view with two grooved-rail tracks in asphalt, kerbs and lane edges
// parallel to them, rain on the windscreen. No ground truth exists; the rails' image
// positions were checked by hand on row profiles of the frame (the bright rail heads).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>

#include "divcam/model/circle.hpp"
#include "divcam/rails/alpha_estimate.hpp"
#include "divcam/rails/rail_meter.hpp"
#include "spacing_change.hpp"

namespace divcam::rails {
namespace {

const std::string kPilsen = std::string(DIVCAM_REAL_DATA_DIR) + "/pilsen_tram_frame_0019880.png";

// Hand-checked rail-head positions (u, v) in pixels, rails left to right.
const std::array<std::vector<cv::Point2d>, 4> kRails = {{
    {{310, 350}, {246, 400}, {185, 450}, {130, 500}},
    {{427, 350}, {327, 450}, {281, 500}, {195, 600}},
    {{644, 400}, {630, 450}, {616, 500}, {591, 600}},
    {{808, 400}, {818, 450}, {828, 500}, {842, 600}},
}};

// The frame, or empty when the workspace's real data is not beside this checkout (the
// tests then skip, saying so); a file that is there but unreadable is a failure.
cv::Mat pilsen() {
  if (!std::filesystem::exists(kPilsen)) return {};
  cv::Mat grey = cv::imread(kPilsen, cv::IMREAD_GRAYSCALE);
  if (grey.empty()) ADD_FAILURE() << "cannot read " << kPilsen;
  return grey;
}

const std::string kNoPilsen = kPilsen + " is not there (configure with -DDIVCAM_REAL_DATA_DIR=...)";

double gap_px(const Rail& rail, const cv::Point2d& p, const model::Normalization& norm, double alpha) {
  const auto d = model::signed_distance_to_distorted_line(rail.line, alpha, norm.to_normalized({p.x, p.y}));
  return d ? std::abs(*d) * norm.pixels_per_unit() : 1e9;
}

TEST(RailMeterReal, PilsenFindsTheFourRailsWithoutHints) {
  const cv::Mat grey = pilsen();
  if (grey.empty()) GTEST_SKIP() << kNoPilsen;
  const model::Normalization norm(grey.cols, grey.rows);
  const double alpha = -0.2;  // a guess: the lens is unknown
  RailMeter meter(norm, alpha);
  const Measurement m = meter.measure(grey);
  ASSERT_TRUE(m.ok) << "flags " << m.flags;
  ASSERT_EQ(m.rails.size(), 4u);
  for (int k = 0; k < 4; ++k)
    for (const cv::Point2d& p : kRails[k])
      // Within 3 px where the rails have points; up to 10 px at the ends, where the arc of
      // the guessed alpha bends less than the lens (the rails are 150 px apart and more).
      EXPECT_LT(gap_px(m.rails[k], p, norm, alpha), 12.0) << "rail " << k << " at (" << p.x << ", " << p.y << ")";
  // Plausible: tram tracks are typically 2.8-3.6 m apart (../shared/data/real/README.md);
  // this pair is wider apart or not quite parallel (docs/accuracy.md, Rails).
  EXPECT_GT(m.distance_m, 3.0);
  EXPECT_LT(m.distance_m, 5.0);
  // The spacing changes across the view by more than its own noise (the left track bends
  // in the lower left, or the guessed alpha bends its arc less than the lens does), and
  // sigma covers the spread of the spacings in view.
  ASSERT_TRUE(m.spacing_change_m && m.spacing_change_sigma_m);
  const double spread = SpacingChange{*m.spacing_change_m, *m.spacing_change_sigma_m}.spread_m();
  EXPECT_GT(spread, 0.02);
  // The rest of sigma, the lines' noise, is small: the four rails are well fitted.
  EXPECT_LT(m.sigma_m, spread + 0.02);
  ASSERT_TRUE(m.gauge_tilt_deg);
  EXPECT_LT(std::abs(*m.gauge_tilt_deg), 10.0);

  // The kerb beside the left track has no partner rail: even without the equal-gauge
  // check it is in no track, and the outer left rail is found.
  RailMeterOptions unchecked;
  unchecked.selection.max_roll_deg = 90.0;
  const Measurement kerb = RailMeter(norm, alpha, unchecked).measure(grey);
  ASSERT_EQ(kerb.rails.size(), 4u);
  EXPECT_LT(gap_px(kerb.rails[0], kRails[0][1], norm, alpha), 12.0) << "pairing is what keeps the kerb out";
}

// The lens estimated from the frame's own straight lines (poles, kerbs, the rails):
// barrel distortion of a plausible size, and the same four rails. The estimated alpha
// bends the arcs less than the left track bends in the lower left (a curve of the track
// or a lens beyond the one-parameter model), so the arcs miss the rails' lower ends by up
// to 14 px; within 4 px elsewhere.
TEST(RailMeterReal, PilsenWithAlphaFromTheFrame) {
  const cv::Mat grey = pilsen();
  if (grey.empty()) GTEST_SKIP() << kNoPilsen;
  const model::Normalization norm(grey.cols, grey.rows);
  const AlphaEstimate estimate = estimate_alpha(grey, norm);
  EXPECT_LT(estimate.alpha, -0.02) << "a wide-angle cab camera has barrel distortion";
  EXPECT_GT(estimate.alpha, -0.4);
  EXPECT_LT(estimate.sigma, 0.02);
  RailMeter meter(norm, estimate.alpha);
  const Measurement m = meter.measure(grey);
  ASSERT_EQ(m.rails.size(), 4u);
  for (int k = 0; k < 4; ++k)
    for (const cv::Point2d& p : kRails[k])
      EXPECT_LT(gap_px(m.rails[k], p, norm, estimate.alpha), 16.0) << "rail " << k << " at (" << p.x << ", " << p.y << ")";
  // With these arcs the four lines are far from meeting in one point: on the farthest
  // transversal all four rails reach, near the vanishing point, their spacing is metres off
  // the near one's. No distance, and the flag says why.
  EXPECT_FALSE(m.ok);
  EXPECT_EQ(m.flags, kNotParallel) << flag_text(m.flags);
  ASSERT_TRUE(m.spacing_change_m && m.spacing_change_sigma_m);
  EXPECT_GT(std::abs(*m.spacing_change_m), 1.0);
  EXPECT_GT(std::abs(*m.spacing_change_m), 3.0 * *m.spacing_change_sigma_m);
}

// The Norway cab video (../shared/data/real/cab_video_norway): frames 452-479 run along a
// straight double track, the neighbour's outer rail with a second, fainter line a few
// pixels beside it. Tracking a frame's rails into the same frame must find the rails the
// full search found, with their points, and a distance within the full search's sigma
// (the band and its vanishing point take a slightly different set of points).
TEST(RailMeterReal, NorwayTrackingFindsTheRailsTheFullSearchFound) {
  const std::string video = std::string(DIVCAM_REAL_DATA_DIR) + "/cab_video_norway/double_track_station.mp4";
  if (!std::filesystem::exists(video)) GTEST_SKIP() << video << " is not there";
  cv::VideoCapture capture(video);
  ASSERT_TRUE(capture.isOpened()) << "cannot open " << video;
  cv::Mat frame, grey;
  int checked = 0;
  for (int index = 0; index <= 479 && capture.read(frame); ++index) {
    if (index < 452 || index % 9 != 2) continue;  // 452, 461, 470, 479
    cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
    // The lens, roll and track width `divcam measure --estimate-alpha` learns from the video.
    RailMeterOptions options;
    options.roll_deg = 0.086;
    options.track_width = 0.506;
    RailMeter meter(model::Normalization(grey.cols, grey.rows), 0.078, options);
    const Measurement searched = meter.measure(grey);
    ASSERT_TRUE(searched.ok) << "frame " << index << ": flags " << searched.flags;
    const Measurement tracked = meter.measure(grey);
    ASSERT_TRUE(tracked.ok) << "frame " << index << ": flags " << tracked.flags;
    EXPECT_TRUE(tracked.tracked) << "frame " << index;
    EXPECT_LT(std::abs(tracked.distance_m - searched.distance_m), searched.sigma_m) << "frame " << index;
    for (std::size_t k = 0; k < 4; ++k)
      EXPECT_GE(tracked.rails[k].points_px.size(), searched.rails[k].points_px.size() * 9 / 10)
          << "frame " << index << ", rail " << k;
    ++checked;
  }
  EXPECT_EQ(checked, 4) << "the video ends early";
}

}  // namespace
}  // namespace divcam::rails
