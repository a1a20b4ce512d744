// The live synthetic FrameSource: sequence numbers, CLOCK_MONOTONIC pacing at the set
// rate, the seamless loop, the demo's board-then-rails order and its errors.
#include <gtest/gtest.h>
#include <time.h>

#include "divcam/core/error.hpp"
#include "synth/synth_source.hpp"

namespace divcam::capture {
namespace {

using namespace std::chrono_literals;

std::vector<image::Frame> read_frames(FrameSource& source, int count) {
  std::vector<image::Frame> frames(static_cast<std::size_t>(count));
  for (auto& frame : frames) {
    ReadStatus status;
    while ((status = source.read(frame, 5000ms)) == ReadStatus::timeout) {
    }
    EXPECT_EQ(status, ReadStatus::frame);
  }
  return frames;
}

bool same_pixels(const image::Frame& a, const image::Frame& b) {
  const auto x = a.view().data, y = b.view().data;
  return x.size() == y.size() && std::equal(x.begin(), x.end(), y.begin());
}

TEST(SynthSource, DeliversPacedNumberedFramesThatLoop) {
  const double fps = 50.0;
  auto source = open_synth_source("rails?size=160x90&fps=50&loop=4&supersampling=1&format=GREY&distance=5");
  const SourceInfo info = source->info();
  EXPECT_EQ(info.backend, "synth");
  EXPECT_EQ(info.width, 160);
  EXPECT_EQ(info.format, image::PixelFormat::GREY);
  EXPECT_EQ(info.metadata.at("truth.track_distance_m"), "5");
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  const std::int64_t opened = now.tv_sec * 1'000'000'000LL + now.tv_nsec;
  const auto frames = read_frames(*source, 9);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].info.sequence, i);
    EXPECT_EQ(frames[i].format(), image::PixelFormat::GREY);
    EXPECT_GE(frames[i].info.timestamp_ns, opened);  // CLOCK_MONOTONIC
    // Never faster than the set rate: frame i is due i / fps after frame 0.
    EXPECT_GE(frames[i].info.timestamp_ns - frames[0].info.timestamp_ns,
              static_cast<std::int64_t>(static_cast<double>(i) * 1e9 / fps) - 1);
  }
  EXPECT_FALSE(same_pixels(frames[0], frames[1]));  // the camera drives along
  EXPECT_TRUE(same_pixels(frames[0], frames[4]));   // the loop of 4 frames repeats
  EXPECT_TRUE(same_pixels(frames[3], frames[7]));
  EXPECT_EQ(source->stats().frames, 9u);
}

TEST(SynthSource, ARendererThatFallsBehindDelaysTheStreamInsteadOfBursting) {
  // Rendering 640x360 at 4 samples per pixel takes far longer than 5 ms, so the 6 frames
  // of the loop come late, as they are rendered; from then on they are repeated from
  // memory. The repeats keep the rate (200 fps) from the last late frame on: a schedule
  // kept from frame 0 would owe them all and deliver them in one burst.
  auto source = open_synth_source("rails?size=640x360&fps=200&loop=6&supersampling=2&format=GREY");
  const auto frames = read_frames(*source, 12);
  const std::int64_t interval = 5'000'000;
  EXPECT_GE(frames[11].info.timestamp_ns - frames[5].info.timestamp_ns, 6 * interval - 1000);
  EXPECT_TRUE(same_pixels(frames[5], frames[11]));
}

TEST(SynthSource, DemoShowsTheBoardFirstThenLoopsTheRails) {
  auto source = open_synth_source("demo?size=128x96&fps=200&loop=2&board_frames=2&supersampling=1&format=BGR24");
  EXPECT_EQ(source->info().metadata.at("truth.scene"), "demo");
  const auto frames = read_frames(*source, 6);
  EXPECT_EQ(frames[0].format(), image::PixelFormat::BGR24);
  EXPECT_FALSE(same_pixels(frames[0], frames[2]));  // board, then rails
  EXPECT_TRUE(same_pixels(frames[2], frames[4]));   // only the rails loop
  EXPECT_TRUE(same_pixels(frames[3], frames[5]));
}

TEST(SynthSource, StopsAfterMaxFrames) {
  SourceOptions options;
  options.max_frames = 2;
  auto source = open_synth_source("board?size=96x64&fps=500&loop=3&supersampling=1", options);
  image::Frame frame;
  read_frames(*source, 2);
  EXPECT_EQ(source->read(frame, 100ms), ReadStatus::end_of_stream);
}

TEST(SynthSource, TimesOutRatherThanBlocking) {
  // 0.5 fps: the second frame is due two seconds after the first.
  auto source = open_synth_source("board?size=96x64&fps=0.5&loop=2&supersampling=1");
  read_frames(*source, 1);
  image::Frame frame;
  EXPECT_EQ(source->read(frame, 20ms), ReadStatus::timeout);
  EXPECT_EQ(source->stats().timeouts, 1u);
}

// Every pixel format is accepted, and the error for another names them all.
TEST(SynthSource, TakesEveryPixelFormatAndListsThemWhenRefusing) {
  for (const image::PixelFormat f : image::pixel_formats()) {
    auto source = open_synth_source("rails?size=64x48&fps=200&loop=1&supersampling=1&format=" +
                                    std::string(image::name(f)));
    EXPECT_EQ(source->info().format, f) << image::name(f);
    EXPECT_EQ(read_frames(*source, 1)[0].format(), f) << image::name(f);
  }
  try {
    open_synth_source("rails?format=RGB565");
    FAIL() << "RGB565 is no pixel format of divcam";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("'RGB565'"), std::string::npos) << message;
    for (const image::PixelFormat f : image::pixel_formats())
      EXPECT_NE(message.find(std::string(image::name(f))), std::string::npos) << message;
  }
}

TEST(SynthSource, RefusesUnknownScenesAndSettings) {
  EXPECT_THROW(open_synth_source("forest"), Error);
  EXPECT_THROW(open_synth_source("rails?zoom=3"), Error);
  EXPECT_THROW(open_synth_source("rails?alpha"), Error);
  EXPECT_THROW(open_synth_source("rails?format=RGB565"), Error);
  EXPECT_THROW(open_synth_source("rails?loop=0"), Error);
  EXPECT_THROW(open_synth_source("rails?distance=1"), Error);
}

}  // namespace
}  // namespace divcam::capture
