// Device listing: capture nodes with their formats, sizes and rates as the driver
// enumerates them; other nodes left out.
#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <filesystem>
#include <fstream>

#include "divcam/capture/device_list.hpp"
#include "divcam/image/pixel_format.hpp"
#include "emulated_v4l2_device.hpp"

namespace divcam::capture {
namespace {

using testing::EmulatedConfig;
using testing::EmulatedV4l2Device;

TEST(DeviceList, DescribesEveryFormatSizeAndRateTheDriverEnumerates) {
  EmulatedConfig config;
  config.formats = {{image::PixelFormat::YUYV, {{640, 480}, {320, 240}}, {30, 15}},
                    {image::PixelFormat::MJPEG, {{1280, 720}}, {60, 30, 5}}};
  config.extra_fourcc = v4l2_fourcc('B', 'A', '8', '1');
  EmulatedV4l2Device device(config);
  const auto devices = list_v4l2_devices(device, {"/dev/video0", "/dev/video1"});
  ASSERT_EQ(devices.size(), 1u) << "/dev/video1 does not exist";
  const auto& d = devices[0];
  EXPECT_EQ(d.card, "Emulated Camera");
  ASSERT_EQ(d.formats.size(), 3u);
  EXPECT_EQ(d.formats[0].format, image::PixelFormat::YUYV);
  ASSERT_EQ(d.formats[0].sizes.size(), 2u);
  EXPECT_EQ(d.formats[0].sizes[1].width, 320);
  EXPECT_EQ(d.formats[0].sizes[1].fps, (std::vector<double>{30, 15}));
  EXPECT_EQ(d.formats[1].sizes[0].fps, (std::vector<double>{60, 30, 5}));
  EXPECT_EQ(image::fourcc_text(d.formats[2].fourcc), "BA81");
  EXPECT_FALSE(d.formats[2].format) << "a format divcam does not handle is listed as such";
  EXPECT_EQ(device.open_handles(), 0u);
}

TEST(DeviceList, LeavesOutNodesThatAreNotCaptureDevices) {
  EmulatedConfig config;
  config.capture_capable = false;
  EmulatedV4l2Device metadata(config);
  EXPECT_TRUE(list_v4l2_devices(metadata, {"/dev/video0"}).empty());
}

TEST(DeviceList, FindsVideoNodesInNumericOrder) {
  const auto dir = std::filesystem::path(DIVCAM_BINARY_DIR) / "device_list_test_dev";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (const char* name : {"video10", "video2", "video0", "videoX", "vbi0", "video"}) std::ofstream(dir / name);
  const auto nodes = v4l2_device_nodes(dir.string());
  EXPECT_EQ(nodes, (std::vector<std::string>{(dir / "video0").string(), (dir / "video2").string(),
                                             (dir / "video10").string()}));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace divcam::capture
