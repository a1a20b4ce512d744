// What a V4L2 capture device offers: its formats (VIDIOC_ENUM_FMT), their frame sizes
// (VIDIOC_ENUM_FRAMESIZES) and frame rates (VIDIOC_ENUM_FRAMEINTERVALS).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "divcam/capture/v4l2_device.hpp"
#include "divcam/image/pixel_format.hpp"

namespace divcam::capture {

struct V4l2FrameSize {
  int width = 0;
  int height = 0;
  // Discrete rates in frames per second, fastest first. For a stepwise or continuous
  // interval range the two ends (fastest, slowest).
  std::vector<double> fps;
};

struct V4l2SizeRange {  // VIDIOC_ENUM_FRAMESIZES of type STEPWISE or CONTINUOUS
  int min_width = 0, max_width = 0, step_width = 1;
  int min_height = 0, max_height = 0, step_height = 1;
};

struct V4l2FormatDescription {
  std::uint32_t fourcc = 0;
  std::string description;                  // the driver's, e.g. "Motion-JPEG"
  std::optional<image::PixelFormat> format; // nullopt: a format divcam does not handle
  bool emulated = false;                    // converted by libv4l, not native
  std::vector<V4l2FrameSize> sizes;         // discrete sizes
  std::optional<V4l2SizeRange> size_range;  // stepwise/continuous sizes (rates at max size)
};

// "YUYV", "MJPG", ... from a V4L2 four-character code.
std::string fourcc_text(std::uint32_t fourcc);

std::vector<V4l2FormatDescription> enumerate_formats(V4l2Device& device, int fd);

}  // namespace divcam::capture
