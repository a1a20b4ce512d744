#include "divcam/capture/v4l2_mjpeg.hpp"

namespace divcam::capture {

std::optional<std::string> mjpeg_marker_problem(std::span<const std::uint8_t> jpeg) {
  std::size_t end = jpeg.size();
  while (end > 0 && jpeg[end - 1] == 0) --end;
  if (end < 4) return "MJPEG frame of " + std::to_string(jpeg.size()) + " bytes is too short";
  if (jpeg[0] != 0xFF || jpeg[1] != 0xD8) return std::string("MJPEG frame does not start with SOI (FF D8)");
  if (jpeg[end - 2] != 0xFF || jpeg[end - 1] != 0xD9)
    return "MJPEG frame of " + std::to_string(jpeg.size()) + " bytes does not end with EOI (FF D9): truncated";
  return std::nullopt;
}

}  // namespace divcam::capture
