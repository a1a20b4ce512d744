// A cheap completeness check of an MJPEG frame before decoding: a JPEG starts with the
// SOI marker (FF D8) and ends with EOI (FF D9). A frame the camera cut short (USB packet
// loss, a buffer too small) lacks the EOI; libjpeg would pad it with grey and decode it
// "successfully", so the markers are checked first.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include <opencv2/core.hpp>

#include "divcam/image/frame.hpp"

namespace divcam::capture {

// What is wrong with the frame, or nullopt when both markers are in place. Zero bytes
// after the EOI (UVC cameras pad to their payload size) are allowed.
std::optional<std::string> mjpeg_marker_problem(std::span<const std::uint8_t> jpeg);

// Checks the markers, decodes (image::to_bgr) and checks the size of one frame of a
// `width` x `height` MJPEG stream into BGR24 `out`; `scratch` keeps the decoder's image
// between calls. Returns what is wrong, or nullopt when `out` holds the frame.
std::optional<std::string> decode_mjpeg_frame(std::span<const std::uint8_t> jpeg, int width, int height,
                                              cv::Mat& scratch, image::Frame& out);

}  // namespace divcam::capture
