// /metrics text: counters by reason, the drop counts by name and cumulative histogram buckets.
#include <gtest/gtest.h>

#include "divcam/daemon/metrics.hpp"

namespace divcam::daemon {
namespace {

TEST(Metrics, RendersCountersDropsByReasonAndGauges) {
  Metrics m;
  m.frames_captured = 12;
  m.frames_published = 10;
  m.drop(DropReason::queue_full);
  m.drop(DropReason::queue_full);
  m.alpha = -0.25;
  const std::string text = m.prometheus_text();
  EXPECT_NE(text.find("divcam_frames_captured_total 12\n"), std::string::npos);
  EXPECT_NE(text.find("divcam_frames_published_total 10\n"), std::string::npos);
  EXPECT_NE(text.find("divcam_frames_dropped_total{reason=\"queue_full\"} 2\n"), std::string::npos);
  EXPECT_NE(text.find("divcam_frames_dropped_total{reason=\"not_calibrated\"} 0\n"), std::string::npos);
  EXPECT_NE(text.find("divcam_alpha -0.25\n"), std::string::npos);
}

// What a scraper needs to tell which build answers and whether frames still come.
TEST(Metrics, NameTheBuildAndWhenTheLastFrameWasPublished) {
  Metrics m;
  EXPECT_NE(m.prometheus_text().find("divcam_last_frame_timestamp_seconds 0\n"), std::string::npos);
  m.last_frame_unix_ns = 1'766'500'000'250'000'000;
  const std::string text = m.prometheus_text();
  EXPECT_NE(text.find("divcam_build_info{version=\"" DIVCAM_VERSION "\"} 1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("divcam_last_frame_timestamp_seconds 1766500000.25\n"), std::string::npos) << text;
}

// The node's summary and /metrics list the same drop counts under the same names.
TEST(Metrics, DropCountsNameEveryReasonAndTheSourcesOwn) {
  Metrics m;
  m.drop(DropReason::processing_error);
  m.source_sequence_gaps = 3;
  m.source_corrupt = 4;
  const std::vector<std::pair<std::string, std::uint64_t>> expected{
      {"queue_full", 0}, {"not_calibrated", 0}, {"processing_error", 1}, {"source_gap", 3}, {"source_corrupt", 4}};
  EXPECT_EQ(m.drop_counts(), expected);
  const std::string text = m.prometheus_text();
  for (const auto& [reason, count] : expected)
    EXPECT_NE(text.find("divcam_frames_dropped_total{reason=\"" + reason + "\"} " + std::to_string(count) + "\n"),
              std::string::npos)
        << reason << "\n" << text;
}

TEST(Metrics, HistogramBucketsAreCumulative) {
  Metrics m;
  m.undistort.observe(0.0003);  // <= 0.0005
  m.undistort.observe(0.003);   // <= 0.005
  m.undistort.observe(7.0);     // +Inf only
  const std::string text = m.prometheus_text();
  EXPECT_NE(text.find("divcam_undistort_seconds_bucket{le=\"0.0005\"} 1\n"), std::string::npos);
  EXPECT_NE(text.find("divcam_undistort_seconds_bucket{le=\"0.002\"} 1\n"), std::string::npos);
  EXPECT_NE(text.find("divcam_undistort_seconds_bucket{le=\"0.005\"} 2\n"), std::string::npos);
  EXPECT_NE(text.find("divcam_undistort_seconds_bucket{le=\"0.5\"} 2\n"), std::string::npos);
  EXPECT_NE(text.find("divcam_undistort_seconds_bucket{le=\"+Inf\"} 3\n"), std::string::npos);
  EXPECT_NE(text.find("divcam_undistort_seconds_count 3\n"), std::string::npos);
}

}  // namespace
}  // namespace divcam::daemon
