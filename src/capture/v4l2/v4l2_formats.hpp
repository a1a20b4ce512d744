// The formats a V4L2 capture device offers, enumerated through the device seam.
#pragma once

#include <vector>

#include "divcam/capture/device_list.hpp"
#include "v4l2/v4l2_device.hpp"

namespace divcam::capture {

std::vector<V4l2FormatDescription> enumerate_formats(V4l2Device& device, int fd);

}  // namespace divcam::capture
