// V4L2 controls by name against the emulated driver: v4l2-ctl's names, range and menu
// checks with errors that name the control, values set in the driver's order.
#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <fcntl.h>

#include "v4l2/v4l2_controls.hpp"
#include "divcam/core/error.hpp"
#include "emulated_v4l2_device.hpp"

namespace divcam::capture {
namespace {

using testing::EmulatedV4l2Device;

TEST(V4l2Controls, KeysAreTheNamesV4l2CtlPrints) {
  // Pairs as `v4l2-ctl --list-ctrls` shows them for a UVC camera.
  EXPECT_EQ(control_key("Exposure Time, Absolute"), "exposure_time_absolute");
  EXPECT_EQ(control_key("White Balance, Automatic"), "white_balance_automatic");
  EXPECT_EQ(control_key("Power Line Frequency"), "power_line_frequency");
  EXPECT_EQ(control_key("Auto Exposure"), "auto_exposure");
  EXPECT_EQ(control_key("  Gain  "), "gain");
  EXPECT_EQ(control_key("Pan, Absolute"), "pan_absolute");
}

class ControlsOnEmulatedDevice : public ::testing::Test {
 protected:
  EmulatedV4l2Device device;
  int fd = device.open("/dev/video0", O_RDWR | O_NONBLOCK);
  void TearDown() override { device.close(fd); }

  std::string error_of(const std::map<std::string, std::int64_t>& requested) {
    try {
      apply_controls(device, fd, requested, "/dev/video0");
    } catch (const Error& e) {
      return e.what();
    }
    return {};
  }
};

TEST_F(ControlsOnEmulatedDevice, ListsTheDriversControlsWithoutClassHeadings) {
  const auto controls = query_controls(device, fd);
  std::vector<std::string> keys;
  for (const auto& c : controls) keys.push_back(c.key);
  EXPECT_EQ(keys, (std::vector<std::string>{"brightness", "gain", "white_balance_temperature", "auto_exposure",
                                            "exposure_time_absolute", "pan_absolute"}));
  EXPECT_EQ(controls[1].minimum, 0);
  EXPECT_EQ(controls[1].maximum, 255);
}

TEST_F(ControlsOnEmulatedDevice, SetsValuesInRangeAndTheDriverHoldsThem) {
  const std::map<std::string, std::int64_t> requested{
      {"gain", 0}, {"brightness", -64}, {"white_balance_temperature", 6500},
      {"exposure_time_absolute", 1000}, {"auto_exposure", V4L2_EXPOSURE_MANUAL}};
  apply_controls(device, fd, requested, "/dev/video0");
  EXPECT_EQ(device.control_value(V4L2_CID_GAIN), 0);
  EXPECT_EQ(device.control_value(V4L2_CID_BRIGHTNESS), -64);
  EXPECT_EQ(device.control_value(V4L2_CID_WHITE_BALANCE_TEMPERATURE), 6500);
  EXPECT_EQ(device.control_value(V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL);
  EXPECT_EQ(device.control_value(V4L2_CID_EXPOSURE_ABSOLUTE), 1000);
}

TEST_F(ControlsOnEmulatedDevice, RejectsEachBadValueWithTheReason) {
  EXPECT_NE(error_of({{"exposure", 10}}).find("unknown V4L2 control 'exposure' on /dev/video0; the driver has: "
                                              "brightness, gain"),
            std::string::npos);
  EXPECT_NE(error_of({{"gain", 256}}).find("'gain' = 256 on /dev/video0 is outside the driver's range [0, 255]"),
            std::string::npos);
  EXPECT_NE(error_of({{"gain", -1}}).find("outside the driver's range"), std::string::npos);
  EXPECT_NE(error_of({{"white_balance_temperature", 5005}}).find("off the driver's step: allowed are 2800 + k * 10"),
            std::string::npos);
  EXPECT_NE(error_of({{"auto_exposure", 2}}).find("is not a menu entry; the entries are 1 (Manual Mode), 3 (Aperture "
                                                  "Priority Mode)"),
            std::string::npos);
  EXPECT_NE(error_of({{"pan_absolute", 0}}).find("read-only"), std::string::npos);
  // Nothing was set: every value is checked before the first is written.
  EXPECT_EQ(error_of({{"brightness", 10}, {"gain", 999}}).empty(), false);
  EXPECT_EQ(device.control_value(V4L2_CID_BRIGHTNESS), 0);
}

}  // namespace
}  // namespace divcam::capture
