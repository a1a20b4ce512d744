// libcamera allows one CameraManager per process (a second one is fatal), so every
// libcamera user in divcam shares this one.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include "divcam/image/pixel_format.hpp"

namespace libcamera {
class CameraManager;
}

namespace divcam::capture {

// The process's started CameraManager, created on first use and stopped when the last
// user lets go. Throws divcam::Error when it cannot start. libcamera's own log is kept
// to errors unless LIBCAMERA_LOG_LEVELS says otherwise.
std::shared_ptr<libcamera::CameraManager> shared_camera_manager();

// libcamera's pixel format codes (DRM fourccs) for divcam's formats and back. They equal
// the V4L2 codes except GREY (libcamera R8) and BGR24 (libcamera RGB888: DRM names the
// bytes from the most significant, so its memory order is B, G, R).
std::uint32_t libcamera_fourcc(image::PixelFormat format);
std::optional<image::PixelFormat> from_libcamera_fourcc(std::uint32_t code);

}  // namespace divcam::capture
