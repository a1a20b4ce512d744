#include "v4l2/v4l2_mjpeg.hpp"

#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"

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

std::optional<std::string> decode_mjpeg_frame(std::span<const std::uint8_t> jpeg, int width, int height,
                                              cv::Mat& scratch, image::Frame& out) {
  if (auto problem = mjpeg_marker_problem(jpeg)) return problem;
  try {
    image::to_bgr({image::PixelFormat::MJPEG, width, height, 0, jpeg}, scratch);
  } catch (const Error& e) {
    return std::string(e.what());
  }
  if (scratch.cols != width || scratch.rows != height)
    return "MJPEG frame of " + std::to_string(scratch.cols) + "x" + std::to_string(scratch.rows) + " in a " +
           std::to_string(width) + "x" + std::to_string(height) + " stream";
  out.assign(image::PixelFormat::BGR24, width, height, scratch.step,
             {scratch.data, scratch.step * static_cast<std::size_t>(height)});
  return std::nullopt;
}

}  // namespace divcam::capture
