// What a `v4l2:` URI asks of the V4L2 backend, and the backend's entry for open_source.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "divcam/capture/frame_source.hpp"
#include "divcam/image/pixel_format.hpp"

namespace divcam::capture {

struct V4l2Options {
  std::string path;  // /dev/video0 or /dev/v4l/by-id/... (re-resolved on every reopen)
  // nullopt: the driver's current format if divcam handles it, else the first it lists.
  std::optional<image::PixelFormat> format;
  int width = 0, height = 0;  // 0: keep the driver's
  double fps = 0.0;           // 0: keep the driver's
  unsigned buffer_count = 4;  // asked of VIDIOC_REQBUFS; the driver may grant more or fewer
  bool decode_mjpeg = true;   // deliver MJPEG decoded to BGR24 (false: the JPEG bytes)
  std::map<std::string, std::int64_t> controls;  // by v4l2-ctl name, see v4l2_controls.hpp
  // A stall is no frame for stall_intervals * max(frame interval, exposure) + slack.
  double stall_intervals = 3.0;
  std::chrono::milliseconds stall_slack{20};
  std::chrono::milliseconds startup_grace{1000};  // extra wait for the first frame of a stream
  std::chrono::milliseconds reconnect_initial{20};
  std::chrono::milliseconds reconnect_max{250};  // bounds the delay after the node reappears
  std::uint64_t max_frames = 0;                  // 0: unlimited, else end_of_stream after these
};

// Parses `v4l2:/dev/video0`, `v4l2:by-id:NAME` (/dev/v4l/by-id/NAME), each optionally
// followed by `?key=value&...` with keys format, size (WxH), fps, buffers, raw (1: keep
// MJPEG undecoded) and ctrl.NAME (an integer) for a control. Throws divcam::Error
// naming the problem.
V4l2Options parse_v4l2_uri(const std::string& uri);

// open_source's entry for a `v4l2:` URI (as parse_v4l2_uri takes it).
std::unique_ptr<FrameSource> open_v4l2_source(const std::string& uri, const SourceOptions& options);

}  // namespace divcam::capture
