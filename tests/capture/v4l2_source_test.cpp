// The V4L2 backend against the emulated device: negotiation, streaming, and what the
// backend makes of each fault (survived, counted, reported, no buffer lost).
#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "v4l2/v4l2_source.hpp"
#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"
#include "emulated_v4l2_device.hpp"

namespace divcam::capture {
namespace {

using namespace std::chrono_literals;
using testing::EmulatedConfig;
using testing::EmulatedV4l2Device;
using testing::Fault;

V4l2Options fast_options(std::optional<image::PixelFormat> format = std::nullopt) {
  V4l2Options o;
  o.path = "/dev/video0";
  o.format = format;
  o.fps = 1000;  // 1 ms frame interval
  o.controls = {{"auto_exposure", V4L2_EXPOSURE_MANUAL}, {"exposure_time_absolute", 3}};
  o.reconnect_initial = 2ms;
  o.reconnect_max = 20ms;
  o.startup_grace = 50ms;
  return o;
}

// The delivered picture is the one the device sent for that kernel timestamp: decoded
// to BGR, the delivered frame and the device's rendering (encoded as `sent`) agree
// exactly. An independent check of the timestamp, the buffer pairing and the stride
// handling (the colour maths is the image subsystem's and is the same on both sides).
void expect_matches_device(const image::Frame& frame, const EmulatedV4l2Device& device,
                           image::PixelFormat sent) {
  const auto* produced = device.produced(frame.info.timestamp_ns);
  ASSERT_NE(produced, nullptr) << "timestamp " << frame.info.timestamp_ns << " is not the device's";
  image::Frame encoded;
  image::from_mat(produced->bgr, sent, encoded);
  cv::Mat got, want;
  image::to_bgr(frame.view(), got);
  image::to_bgr(encoded.view(), want);
  ASSERT_EQ(got.size(), want.size());
  EXPECT_EQ(cv::norm(got, want, cv::NORM_INF), 0.0) << image::name(sent);
}

image::Frame read_frame(V4l2Source& source) {
  image::Frame frame;
  for (int attempt = 0; attempt < 100; ++attempt)
    if (source.read(frame, 100ms) == ReadStatus::frame) return frame;
  ADD_FAILURE() << "no frame within 10 s";
  return frame;
}

TEST(V4l2Source, NegotiatesEveryFormatAndDeliversTheDevicesPixels) {
  for (const auto format : {image::PixelFormat::GREY, image::PixelFormat::YUYV, image::PixelFormat::UYVY,
                            image::PixelFormat::NV12, image::PixelFormat::YUV420, image::PixelFormat::BGR24,
                            image::PixelFormat::MJPEG}) {
    for (const cv::Size size : {cv::Size(32, 24), cv::Size(64, 48)}) {
      EmulatedConfig config;
      config.stride_alignment = 64;  // padded rows: a stride bug shows in the pixels
      auto device = std::make_shared<EmulatedV4l2Device>(config);
      auto options = fast_options(format);
      options.width = size.width;
      options.height = size.height;
      V4l2Source source(options, device);
      EXPECT_EQ(source.granted().format, format);
      EXPECT_EQ(source.granted().width, size.width);
      EXPECT_EQ(source.granted().height, size.height);
      const auto info = source.info();
      EXPECT_EQ(info.format, format == image::PixelFormat::MJPEG ? image::PixelFormat::BGR24 : format);
      EXPECT_DOUBLE_EQ(info.fps, 1000.0);
      for (int i = 0; i < 20; ++i) {
        const auto frame = read_frame(source);
        expect_matches_device(frame, *device, format);
      }
      EXPECT_EQ(source.stats().frames, 20u);
      EXPECT_EQ(source.stats().corrupt, 0u);
    }
  }
}

TEST(V4l2Source, ReportsWhatADriverThatAdjustsGranted) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  auto options = fast_options(image::PixelFormat::YUYV);
  options.width = 50;  // nearest: 64x48
  options.height = 40;
  options.fps = 400;  // nearest: 500
  options.buffer_count = 1;  // the driver needs at least 2
  V4l2Source source(options, device);
  EXPECT_EQ(source.granted().width, 64);
  EXPECT_EQ(source.granted().height, 48);
  EXPECT_DOUBLE_EQ(source.granted().fps, 500.0);
  EXPECT_EQ(source.granted().buffer_count, 2u);
  EXPECT_EQ(source.info().width, 64);
  const auto frame = read_frame(source);
  EXPECT_EQ(frame.width(), 64);
  EXPECT_EQ(frame.height(), 48);
  expect_matches_device(frame, *device, image::PixelFormat::YUYV);
}

TEST(V4l2Source, BufferCountIsConfigurableWithinTheDriversLimits) {
  for (const unsigned asked : {2u, 3u, 8u, 32u, 100u}) {
    auto device = std::make_shared<EmulatedV4l2Device>();
    auto options = fast_options();
    options.buffer_count = asked;
    V4l2Source source(options, device);
    EXPECT_EQ(source.granted().buffer_count, std::min(asked, 32u));
    EXPECT_EQ(device->buffers_allocated(), std::min(asked, 32u));
    EXPECT_EQ(device->buffers_in_driver(), std::min(asked, 32u)) << "all buffers queued at start";
  }
}

TEST(V4l2Source, StallTimeoutFollowsFrameIntervalAndExposure) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  auto options = fast_options();
  options.fps = 30;
  options.controls = {{"auto_exposure", V4L2_EXPOSURE_MANUAL}, {"exposure_time_absolute", 3}};
  {
    V4l2Source source(options, device);  // 33.3 ms interval, 0.3 ms exposure
    EXPECT_EQ(source.granted().exposure, 300us);
    EXPECT_EQ(source.granted().stall_timeout, 100ms + options.stall_slack);
  }
  options.controls["exposure_time_absolute"] = 2000;  // 200 ms: longer than the interval
  V4l2Source source(options, device);
  EXPECT_EQ(source.granted().exposure, 200ms);
  EXPECT_EQ(source.granted().stall_timeout, 600ms + options.stall_slack);
}

TEST(V4l2Source, KeepsKernelTimestampsAndSequencesAndCountsGaps) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  std::mt19937 random(7);
  std::uint64_t lost = 0;
  for (std::uint64_t at = 5; at < 400; at += 1 + random() % 40) {
    const auto count = 1 + static_cast<std::uint32_t>(random() % 5);
    device->schedule({at, Fault::drop, 0ms, count});
    lost += count;
  }
  V4l2Source source(fast_options(), device);
  image::Frame frame;
  std::optional<std::uint64_t> previous;
  std::uint64_t gaps_seen = 0;
  for (int i = 0; i < 400; ++i) {
    frame = read_frame(source);
    const auto* produced = device->produced(frame.info.timestamp_ns);
    ASSERT_NE(produced, nullptr);
    EXPECT_EQ(frame.info.sequence, produced->sequence) << "no restart: the kernel's sequence as is";
    if (previous) gaps_seen += frame.info.sequence - *previous - 1;
    previous = frame.info.sequence;
  }
  EXPECT_EQ(source.stats().sequence_gaps, lost);
  EXPECT_EQ(gaps_seen, lost);
}

TEST(V4l2Source, SurvivesUnplugAndReplugAndReappliesControls) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  device->schedule({50, Fault::unplug, 150ms});
  auto options = fast_options();
  options.controls["gain"] = 200;
  V4l2Source source(options, device);
  image::Frame frame;
  std::uint64_t previous = 0;
  std::uint64_t reconnects = 0;
  for (int i = 0; i < 100; ++i) {
    frame = read_frame(source);
    if (i > 0) {
      EXPECT_GT(frame.info.sequence, previous) << "sequences continue across a reopen";
    }
    previous = frame.info.sequence;
    if (source.stats().reconnects != reconnects) {
      // The first frame after the node came back: within 1 s of its return (the
      // backoff is capped at reconnect_max, 20 ms here).
      EXPECT_LT(std::chrono::steady_clock::now() - device->last_replug(), 1s);
      reconnects = source.stats().reconnects;
    }
  }
  EXPECT_EQ(source.v4l2_stats().disconnects, 1u);
  EXPECT_EQ(source.stats().reconnects, 1u);
  EXPECT_EQ(device->control_value(V4L2_CID_GAIN), 200) << "controls set again on the new device";
  EXPECT_EQ(device->buffers_in_driver(), device->buffers_allocated());
}

TEST(V4l2Source, WaitsOutAnAbsentDeviceWithTimeoutsThenRecovers) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  V4l2Source source(fast_options(), device);
  read_frame(source);
  device->unplug(300ms);
  image::Frame frame;
  EXPECT_EQ(source.read(frame, 20ms), ReadStatus::timeout);
  EXPECT_FALSE(source.streaming());
  EXPECT_EQ(device->open_handles(), 0u) << "the dead node's fd is closed";
  EXPECT_EQ(device->live_mappings(), 0u) << "its buffers are unmapped";
  int timeouts = 1;
  ReadStatus status = ReadStatus::timeout;
  while ((status = source.read(frame, 20ms)) == ReadStatus::timeout) ++timeouts;
  EXPECT_EQ(status, ReadStatus::frame);
  EXPECT_GE(timeouts, 5) << "read() returns within its timeout while the device is away";
  EXPECT_TRUE(source.streaming());
  EXPECT_EQ(source.stats().reconnects, 1u);
}

TEST(V4l2Source, RestartsTheStreamAfterEioOnDqbufAndGetsTheLostBufferBack) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  device->schedule({10, Fault::dqbuf_eio});
  device->schedule({20, Fault::dqbuf_eio});
  V4l2Source source(fast_options(), device);
  for (int i = 0; i < 40; ++i) read_frame(source);
  EXPECT_EQ(source.v4l2_stats().io_errors, 2u);
  EXPECT_EQ(source.v4l2_stats().stream_restarts, 2u);
  EXPECT_EQ(source.v4l2_stats().disconnects, 0u);
  EXPECT_EQ(device->buffers_in_driver(), device->buffers_allocated());
}

TEST(V4l2Source, RestartsTheStreamAfterAQueueError) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  device->schedule({10, Fault::queue_error});
  V4l2Source source(fast_options(), device);
  for (int i = 0; i < 30; ++i) read_frame(source);
  EXPECT_EQ(source.v4l2_stats().io_errors, 1u);
  EXPECT_EQ(source.v4l2_stats().stream_restarts, 1u);
  EXPECT_EQ(device->buffers_in_driver(), device->buffers_allocated());
}

TEST(V4l2Source, CountsAStallLongerThanTheTimeoutAndRestarts) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  auto options = fast_options();
  V4l2Source source(options, device);
  const auto limit = source.granted().stall_timeout;  // 3 ms * 3 + 20 ms
  device->schedule({device->frames_produced() + 5, Fault::stall, limit * 3});
  for (int i = 0; i < 20; ++i) read_frame(source);
  EXPECT_EQ(source.stats().timeouts, 1u) << "one stall, past the derived timeout";
  EXPECT_EQ(source.v4l2_stats().stream_restarts, 1u);
  EXPECT_EQ(device->buffers_in_driver(), device->buffers_allocated());
}

TEST(V4l2Source, AShortStallIsNoFault) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  V4l2Source source(fast_options(), device);
  device->schedule({device->frames_produced() + 5, Fault::stall, source.granted().stall_timeout / 3});
  for (int i = 0; i < 20; ++i) read_frame(source);
  EXPECT_EQ(source.stats().timeouts, 0u);
  EXPECT_EQ(source.v4l2_stats().stream_restarts, 0u);
}

TEST(V4l2Source, DropsAndCountsCorruptAndTruncatedMjpeg) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  device->schedule({3, Fault::corrupt_mjpeg});
  device->schedule({6, Fault::truncate});
  device->schedule({9, Fault::error_flag});
  V4l2Source source(fast_options(image::PixelFormat::MJPEG), device);
  for (int i = 0; i < 20; ++i) {
    const auto frame = read_frame(source);
    expect_matches_device(frame, *device, image::PixelFormat::MJPEG);
  }
  EXPECT_EQ(source.stats().corrupt, 3u);
  EXPECT_EQ(source.v4l2_stats().error_buffers, 1u);
  EXPECT_EQ(device->buffers_in_driver(), device->buffers_allocated());
}

TEST(V4l2Source, DropsTruncatedRawFrames) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  device->schedule({4, Fault::truncate});
  V4l2Source source(fast_options(image::PixelFormat::NV12), device);
  for (int i = 0; i < 10; ++i) read_frame(source);
  EXPECT_EQ(source.stats().corrupt, 1u);
}

TEST(V4l2Source, KeepsRawMjpegWhenAsked) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  auto options = fast_options(image::PixelFormat::MJPEG);
  options.decode_mjpeg = false;
  V4l2Source source(options, device);
  EXPECT_EQ(source.info().format, image::PixelFormat::MJPEG);
  const auto frame = read_frame(source);
  EXPECT_EQ(frame.format(), image::PixelFormat::MJPEG);
  expect_matches_device(frame, *device, image::PixelFormat::MJPEG);
}

// 10,000 frames with every fault at seeded random places: all survived, each counted,
// and at the end every buffer is back in the driver's queue and nothing is left open.
TEST(V4l2Source, TenThousandFramesWithFaultsLoseNoBuffer) {
  for (const auto format : {image::PixelFormat::MJPEG, image::PixelFormat::YUYV}) {
    auto device = std::make_shared<EmulatedV4l2Device>();
    std::mt19937 random(2024);
    std::uint64_t unplugs = 0, eios = 0, queue_errors = 0, stalls = 0, drops = 0, bad = 0;
    constexpr std::uint64_t kFrames = 10'000;
    for (std::uint64_t at = 100; at < kFrames; at += 50 + random() % 150) {
      switch (random() % 7) {
        case 0:
          if (unplugs < 4) {
            device->schedule({at, Fault::unplug, 30ms});
            ++unplugs;
          }
          break;
        case 1: device->schedule({at, Fault::dqbuf_eio}), ++eios; break;
        case 2: device->schedule({at, Fault::queue_error}), ++queue_errors; break;
        case 3:
          if (stalls < 4) {
            device->schedule({at, Fault::stall, 60ms});
            ++stalls;
          }
          break;
        case 4: device->schedule({at, Fault::drop, 0ms, 2}), drops += 2; break;
        case 5: device->schedule({at, Fault::error_flag}), ++bad; break;
        default:
          device->schedule({at, format == image::PixelFormat::MJPEG ? Fault::corrupt_mjpeg : Fault::truncate});
          ++bad;
      }
    }
    {
      V4l2Source source(fast_options(format), device);
      image::Frame frame;
      while (source.stats().frames < kFrames) {
        const auto status = source.read(frame, 100ms);
        ASSERT_TRUE(status == ReadStatus::frame || status == ReadStatus::timeout);
        if (status == ReadStatus::frame && source.stats().frames % 97 == 0)
          expect_matches_device(frame, *device, format);
      }
      const auto& s = source.v4l2_stats();
      EXPECT_EQ(s.disconnects, unplugs);
      EXPECT_EQ(s.reconnects, unplugs);
      EXPECT_EQ(s.io_errors, eios + queue_errors);
      EXPECT_EQ(s.timeouts, stalls);
      EXPECT_EQ(s.corrupt, bad);
      EXPECT_GE(s.sequence_gaps, drops);
      // Every frame the device made is delivered, dropped as corrupt, or lost to a fault:
      // each restart or unplug loses at most the 4 buffers' worth still in the queue.
      EXPECT_LE(s.frames + s.corrupt, device->frames_produced());
      EXPECT_GE(s.frames + s.corrupt + (eios + queue_errors + stalls + unplugs + 1) * 4, device->frames_produced());
      EXPECT_EQ(device->buffers_in_driver(), device->buffers_allocated()) << "a buffer leaked";
      EXPECT_EQ(device->live_mappings(), device->buffers_allocated());
    }
    EXPECT_EQ(device->open_handles(), 0u) << "clean shutdown closes the device";
    EXPECT_EQ(device->live_mappings(), 0u) << "clean shutdown unmaps every buffer";
  }
}

TEST(V4l2Source, ShutdownMidStreamReleasesEverything) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  {
    V4l2Source source(fast_options(), device);
    read_frame(source);
  }
  EXPECT_EQ(device->open_handles(), 0u);
  EXPECT_EQ(device->live_mappings(), 0u);
  EXPECT_EQ(device->buffers_allocated(), 0u) << "REQBUFS(0) frees the driver's buffers";
  V4l2Source again(fast_options(), device);  // nothing left busy
  read_frame(again);
}

TEST(V4l2Source, EndsAfterMaxFrames) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  auto options = fast_options();
  options.max_frames = 5;
  V4l2Source source(options, device);
  image::Frame frame;
  int frames = 0;
  while (source.read(frame, 100ms) != ReadStatus::end_of_stream) ++frames;
  EXPECT_EQ(frames, 5);
}

void expect_error(const std::function<void()>& open, const std::string& fragment) {
  try {
    open();
    ADD_FAILURE() << "no error; expected one mentioning '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(V4l2Source, OpenErrorsSayWhatIsWrong) {
  auto device = std::make_shared<EmulatedV4l2Device>();
  auto missing = fast_options();
  missing.path = "/dev/video9";
  expect_error([&] { V4l2Source(missing, device); }, "cannot open V4L2 device /dev/video9");

  EmulatedConfig only_yuyv;
  only_yuyv.formats = {{image::PixelFormat::YUYV, {{32, 24}}, {30}}};
  auto yuyv_device = std::make_shared<EmulatedV4l2Device>(only_yuyv);
  expect_error([&] { V4l2Source(fast_options(image::PixelFormat::NV12), yuyv_device); },
               "does not offer NV12; it offers YUYV");

  EmulatedConfig metadata;
  metadata.capture_capable = false;
  auto metadata_device = std::make_shared<EmulatedV4l2Device>(metadata);
  expect_error([&] { V4l2Source(fast_options(), metadata_device); }, "is not a single-planar video capture node");

  EXPECT_EQ(device->open_handles(), 0u);
  EXPECT_EQ(yuyv_device->open_handles(), 0u) << "a failed open closes what it opened";
}

TEST(V4l2Source, PrefersAFormatDivcamHandles) {
  EmulatedConfig config;
  config.extra_fourcc = v4l2_fourcc('B', 'A', '8', '1');
  config.formats = {{image::PixelFormat::UYVY, {{32, 24}}, {1000}}};
  auto device = std::make_shared<EmulatedV4l2Device>(config);
  V4l2Source source(fast_options(), device);
  EXPECT_EQ(source.granted().format, image::PixelFormat::UYVY);
}

// by-id:NAME names the udev link, which the emulated device knows as an alias of
// /dev/video0: the source opens that link (re-resolved on every reopen), reports it, and
// streams the node behind it; a name without a link is refused with the path tried.
TEST(V4l2Source, OpensByStableId) {
  EmulatedConfig config;
  config.aliases = {"/dev/v4l/by-id/usb-Emulated_Camera-video-index0"};
  auto device = std::make_shared<EmulatedV4l2Device>(config);
  auto options = parse_v4l2_uri("v4l2:by-id:usb-Emulated_Camera-video-index0?fps=1000");
  EXPECT_EQ(options.path, "/dev/v4l/by-id/usb-Emulated_Camera-video-index0");
  V4l2Source source(options, device);
  EXPECT_EQ(device->open_handles(), 1u);
  const SourceInfo info = source.info();
  EXPECT_EQ(info.uri, "v4l2:/dev/v4l/by-id/usb-Emulated_Camera-video-index0");
  EXPECT_EQ(info.metadata.at("v4l2.card"), "Emulated Camera");
  read_frame(source);

  auto other = parse_v4l2_uri("v4l2:by-id:usb-Other_Camera-video-index0?fps=1000");
  try {
    V4l2Source missing(other, std::make_shared<EmulatedV4l2Device>(config));
    ADD_FAILURE() << "a stable id without a link opened";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/v4l/by-id/usb-Other_Camera-video-index0"), std::string::npos) << e.what();
  }
}

TEST(ReconnectBackoff, DoublesFromInitialAndNeverExceedsTheCap) {
  std::mt19937 random(3);
  for (int trial = 0; trial < 100; ++trial) {
    const std::chrono::milliseconds initial(1 + random() % 50), cap(initial.count() + random() % 500);
    ReconnectBackoff backoff(initial, cap);
    auto expected = initial;
    for (int i = 0; i < 20; ++i) {
      const auto delay = backoff.next();
      EXPECT_EQ(delay, expected);
      EXPECT_LE(delay, cap);
      expected = std::min(expected * 2, cap);
    }
    backoff.reset();
    EXPECT_EQ(backoff.next(), initial);
  }
}

}  // namespace
}  // namespace divcam::capture
