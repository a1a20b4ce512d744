// The format adaptation of the processing thread: one source frame in the forms its
// stages need, each made at most once per frame and only when asked for, into buffers
// that only grow (no allocation per frame once running).
#pragma once

#include <opencv2/core.hpp>

#include "divcam/image/frame.hpp"

namespace divcam::daemon {

class FrameFormats {
 public:
  // A new frame: what was made from the one before is stale.
  void next_frame() { grey_ready_ = false; }
  // The distorted frame in 8-bit grey (calibration, the board watch, the rails, a source
  // the remap cannot read).
  const cv::Mat& grey(const image::Frame& frame);
  // The frame in a format remap() takes to `out`: as it is, else converted to GREY or
  // BGR24. Throws divcam::Error when no conversion leads to `out`.
  image::FrameView remappable(const image::Frame& frame, image::PixelFormat out);

 private:
  cv::Mat grey_, converted_;
  bool grey_ready_ = false;  // grey_ holds this frame's
  image::Frame decoded_;
};

}  // namespace divcam::daemon
