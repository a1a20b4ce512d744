// Feeds arbitrary bytes to the live-source URI parsers (the shared option parser, then
// the V4L2, libcamera and shm: ones), which divcamd --check-config runs without opening
// the camera. Each returns options or throws divcam::Error; options it returns are in range.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "divcam/capture/libcamera_source.hpp"
#include "divcam/capture/live_uri.hpp"
#include "divcam/capture/shm_source.hpp"
#include "divcam/capture/v4l2_options.hpp"
#include "divcam/core/error.hpp"

namespace {

void check(const divcam::capture::LiveUri& parts) {
  const bool no_size = parts.width == 0 && parts.height == 0;
  const bool size = parts.width >= 1 && parts.width <= 16384 && parts.height >= 1 && parts.height <= 16384;
  if (!no_size && !size) __builtin_trap();
  if (!std::isfinite(parts.fps) || parts.fps < 0.0) __builtin_trap();
  if (parts.buffers && (*parts.buffers < 1 || *parts.buffers > 32)) __builtin_trap();
  for (const auto& control : parts.controls)
    if (!std::isfinite(control.second) || control.first.empty()) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace capture = divcam::capture;
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (const char* scheme : {"v4l2:", "libcamera:"}) {
    try {
      check(capture::parse_live_uri(text, scheme));
    } catch (const divcam::Error&) {
    }
    try {
      check(capture::parse_live_uri(scheme + text, scheme));
    } catch (const divcam::Error&) {
    }
  }
  try {
    const auto options = capture::parse_v4l2_uri("v4l2:" + text);
    if (options.path.empty()) __builtin_trap();
  } catch (const divcam::Error&) {
  }
  try {
    (void)capture::parse_libcamera_uri("libcamera:" + text);
  } catch (const divcam::Error&) {
  }
  try {
    if (capture::parse_shm_uri("shm:" + text).name.empty()) __builtin_trap();
  } catch (const divcam::Error&) {
  }
  return 0;
}
