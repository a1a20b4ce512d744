// The V4L2 backend against the real kernel: every /dev/video* capture node of this
// machine (for example the vivid test driver: `modprobe vivid`). Skips, saying why,
// when there is none.
#include <gtest/gtest.h>

#include "divcam/capture/device_list.hpp"
#include "v4l2/v4l2_source.hpp"

namespace divcam::capture {
namespace {

TEST(V4l2RealDevice, StreamsFramesFromEachCaptureNode) {
  const auto nodes = v4l2_device_nodes();
  if (nodes.empty()) GTEST_SKIP() << "no /dev/video* node on this machine (load vivid or plug in a camera)";
  const auto devices = list_v4l2_devices(*system_v4l2_device(), nodes);
  if (devices.empty())
    GTEST_SKIP() << nodes.size() << " /dev/video* node(s), none a video capture device this user can open";
  for (const auto& d : devices) {
    const bool handled = std::any_of(d.formats.begin(), d.formats.end(), [](const auto& f) { return f.format; });
    if (!handled) continue;
    V4l2Options options;
    options.path = d.path;
    V4l2Source source(options);
    image::Frame frame;
    int frames = 0;
    for (int i = 0; i < 100 && frames < 10; ++i)
      if (source.read(frame, std::chrono::milliseconds(200)) == ReadStatus::frame) ++frames;
    EXPECT_EQ(frames, 10) << d.path << " (" << d.card << ")";
    EXPECT_EQ(frame.width(), source.granted().width);
    EXPECT_EQ(frame.height(), source.granted().height);
    EXPECT_GT(frame.info.timestamp_ns, 0);
  }
}

}  // namespace
}  // namespace divcam::capture
