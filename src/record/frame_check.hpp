// The geometry check every frame decoder applies (divcam.RawFrame, foxglove.RawImage and
// CompressedImage, sensor_msgs/msg/Image and CompressedImage), so a view it returns never
// reaches past its message.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

#include "divcam/image/frame.hpp"

namespace divcam::record {

// A view of `data` as a frame. Throws divcam::Error, naming `what` (e.g. "frame
// message"), when a side is 0 or above 32768, a 4:2:x format has an odd width, the stride
// is below the format's minimum or above 8 times it, or the byte count is not exactly
// what format, size and stride require (MJPEG: when there are no bytes).
image::FrameView checked_frame_view(image::PixelFormat format, std::uint32_t width, std::uint32_t height,
                                    std::uint32_t stride, std::span<const std::uint8_t> data, std::string_view what);

}  // namespace divcam::record
