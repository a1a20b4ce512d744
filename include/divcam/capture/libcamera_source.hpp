// Live capture through libcamera (Debian's 0.0.3): the camera by index or id, one stream
// configured for format and size, buffers from a FrameBufferAllocator, requests recycled
// (every completed request goes back to the camera on every path), controls by name.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "divcam/capture/frame_source.hpp"

namespace divcam::capture {

struct LibcameraOptions {
  std::string camera = "0";  // an index into the camera list, or a camera id
  std::optional<image::PixelFormat> format;  // nullopt: the camera's default for video
  int width = 0, height = 0;                 // 0: the camera's default
  double fps = 0.0;                          // 0: the camera's default (else FrameDurationLimits)
  unsigned buffer_count = 4;
  bool decode_mjpeg = true;
  // By libcamera control name (ExposureTime, AnalogueGain, Brightness, ...), checked
  // against the camera's ranges.
  std::map<std::string, double> controls;
  std::uint64_t max_frames = 0;
};

// Parses `libcamera:0`, `libcamera:ID`, optionally with `?format=..&size=WxH&fps=..&
// buffers=N&raw=1&ctrl.NAME=VALUE`.
LibcameraOptions parse_libcamera_uri(const std::string& uri);

struct LibcameraStreamFormat {
  std::string pixel_format;  // libcamera's name, e.g. "YUYV", "MJPEG", "NV12"
  std::optional<image::PixelFormat> format;  // the divcam format, when it handles it
  std::vector<std::pair<int, int>> sizes;
};

struct LibcameraCamera {
  std::string id;
  std::string model;
  std::vector<LibcameraStreamFormat> formats;
  double min_fps = 0.0, max_fps = 0.0;  // from FrameDurationLimits; 0 when not reported
};

// Every camera libcamera finds. Throws divcam::Error when the CameraManager cannot start.
std::vector<LibcameraCamera> list_libcamera_cameras();

class LibcameraSource final : public FrameSource {
 public:
  // Throws divcam::Error when there is no such camera (saying which exist), it is busy,
  // or the configuration or a control is invalid.
  explicit LibcameraSource(LibcameraOptions options);
  ~LibcameraSource() override;
  LibcameraSource(const LibcameraSource&) = delete;
  LibcameraSource& operator=(const LibcameraSource&) = delete;

  SourceInfo info() const override;
  ReadStatus read(image::Frame& out, std::chrono::milliseconds timeout) override;
  SourceStats stats() const override;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

// open_source's entry for a `libcamera:` URI (as parse_libcamera_uri takes it).
std::unique_ptr<FrameSource> open_libcamera_source(const std::string& uri, const SourceOptions& options);

}  // namespace divcam::capture
