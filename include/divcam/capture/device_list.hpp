// The cameras on this machine, for `divcam devices`: V4L2 capture nodes and libcamera
// cameras, with what each can stream.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "divcam/capture/libcamera_source.hpp"
#include "divcam/image/pixel_format.hpp"

namespace divcam::capture {

class V4l2Device;  // the backend's system-call seam (src/capture/v4l2/v4l2_device.hpp)

// What a V4L2 capture device offers: its formats (VIDIOC_ENUM_FMT), their frame sizes
// (VIDIOC_ENUM_FRAMESIZES) and frame rates (VIDIOC_ENUM_FRAMEINTERVALS).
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

struct V4l2DeviceDescription {
  std::string path;                 // /dev/videoN
  std::vector<std::string> by_id;   // its stable /dev/v4l/by-id names
  std::string driver, card, bus_info;
  std::vector<V4l2FormatDescription> formats;
};

// /dev/video* in numeric order (video2 before video10).
std::vector<std::string> v4l2_device_nodes(const std::string& directory = "/dev");

// The nodes among `paths` that are video capture devices (a UVC camera's metadata node is
// not), with their formats. Nodes that cannot be opened are left out.
std::vector<V4l2DeviceDescription> list_v4l2_devices(V4l2Device& device, const std::vector<std::string>& paths);

struct DeviceList {
  std::vector<V4l2DeviceDescription> v4l2;
  std::vector<LibcameraCamera> libcamera;
  std::string libcamera_error;  // why libcamera could not be asked (empty when it could)
};

// Every camera on this machine (real /dev nodes, libcamera).
DeviceList list_devices();

}  // namespace divcam::capture
