// The cameras on this machine, for `divcam devices`: V4L2 capture nodes and libcamera
// cameras, with what each can stream.
#pragma once

#include <string>
#include <vector>

#include "divcam/capture/libcamera_source.hpp"
#include "divcam/capture/v4l2_device.hpp"
#include "divcam/capture/v4l2_formats.hpp"

namespace divcam::capture {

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
