// Conversions between frames and OpenCV images (OpenCV does the colour maths).
#pragma once

#include <opencv2/core.hpp>

#include "divcam/image/frame.hpp"

namespace divcam::image {

// A cv::Mat header over the frame's plane memory (no copy). For NV12/YUV420 the Mat has
// height*3/2 rows, as cv::cvtColor expects. Throws for MJPEG.
cv::Mat wrap(const FrameView& frame);

// Decoded to 8-bit BGR / 8-bit grey (MJPEG is decoded; corrupt JPEG throws divcam::Error).
void to_bgr(const FrameView& frame, cv::Mat& bgr);
void to_grey(const FrameView& frame, cv::Mat& grey);

// Encodes a BGR or grey image into `out` in `format` (MJPEG at `jpeg_quality`).
void from_mat(const cv::Mat& image, PixelFormat format, Frame& out, int jpeg_quality = 90);

}  // namespace divcam::image
