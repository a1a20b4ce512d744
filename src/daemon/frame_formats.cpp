#include "frame_formats.hpp"

#include <string>

#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"
#include "divcam/remap/remap.hpp"

namespace divcam::daemon {

const cv::Mat& FrameFormats::grey(const image::Frame& frame) {
  if (!grey_ready_) {
    if (frame.format() == image::PixelFormat::GREY) {
      grey_ = image::wrap(frame.view());
    } else {
      image::to_grey(frame.view(), grey_);
    }
    grey_ready_ = true;
  }
  return grey_;
}

image::FrameView FrameFormats::remappable(const image::Frame& frame, image::PixelFormat out) {
  if (remap::supported(frame.format(), out)) return frame.view();
  if (out == image::PixelFormat::GREY) {
    image::from_mat(grey(frame), image::PixelFormat::GREY, decoded_);
  } else {
    image::to_bgr(frame.view(), converted_);
    image::from_mat(converted_, image::PixelFormat::BGR24, decoded_);
  }
  if (!remap::supported(decoded_.format(), out))
    throw Error("cannot produce " + std::string(image::name(out)) + " frames from a " +
                std::string(image::name(frame.format())) + " source; set [undistort] format to GREY or BGR24");
  return decoded_.view();
}

}  // namespace divcam::daemon
