// V4L2 controls by name (exposure, gain, white balance, ...). Names are the driver's
// control names in the spelling of `v4l2-ctl --list-ctrls`: "Exposure Time, Absolute"
// is `exposure_time_absolute`, "White Balance, Automatic" is `white_balance_automatic`.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "v4l2/v4l2_device.hpp"

namespace divcam::capture {

struct V4l2Control {
  std::uint32_t id = 0;
  std::string name;  // the driver's, e.g. "Exposure Time, Absolute"
  std::string key;   // control_key(name)
  std::uint32_t type = 0;  // V4L2_CTRL_TYPE_*
  std::int64_t minimum = 0, maximum = 0, step = 1, default_value = 0;
  std::uint32_t flags = 0;  // V4L2_CTRL_FLAG_*
};

// Lower case, runs of other characters become one '_' (v4l2-ctl's name2var).
std::string control_key(std::string_view name);

// Every control of the device (VIDIOC_QUERYCTRL with V4L2_CTRL_FLAG_NEXT_CTRL), without
// class headings and disabled controls, in the driver's order.
std::vector<V4l2Control> query_controls(V4l2Device& device, int fd);

// Checks each requested control against the driver's list (unknown name, read-only,
// unsupported type, outside [minimum, maximum], off the step grid, invalid menu entry)
// and throws divcam::Error naming the control and what is allowed; then sets them in the
// driver's order, so automatic modes are switched before the manual values they gate.
// `where` names the device in messages.
void apply_controls(V4l2Device& device, int fd, const std::map<std::string, std::int64_t>& requested,
                    const std::string& where);

std::optional<std::int64_t> get_control(V4l2Device& device, int fd, std::uint32_t id);

}  // namespace divcam::capture
