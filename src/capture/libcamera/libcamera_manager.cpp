#include "libcamera/libcamera_manager.hpp"

#include <libcamera/camera_manager.h>
#include <libcamera/formats.h>

#include <cstdlib>
#include <cstring>
#include <mutex>

#include "divcam/core/error.hpp"

namespace divcam::capture {

std::shared_ptr<libcamera::CameraManager> shared_camera_manager() {
  static std::mutex mutex;
  static std::weak_ptr<libcamera::CameraManager> shared;
  const std::lock_guard lock(mutex);
  if (auto manager = shared.lock()) return manager;
  // Read by libcamera's logger when it first logs; a user's setting wins.
  setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", 0);
  auto manager = std::make_shared<libcamera::CameraManager>();  // its destructor stops it
  if (const int result = manager->start(); result != 0)
    throw Error(std::string("libcamera's CameraManager did not start: ") + std::strerror(-result));
  shared = manager;
  return manager;
}

std::uint32_t libcamera_fourcc(image::PixelFormat format) {
  switch (format) {
    case image::PixelFormat::GREY: return libcamera::formats::R8.fourcc();
    case image::PixelFormat::BGR24: return libcamera::formats::RGB888.fourcc();
    default: return image::fourcc(format);
  }
}

std::optional<image::PixelFormat> from_libcamera_fourcc(std::uint32_t code) {
  if (code == libcamera::formats::R8.fourcc()) return image::PixelFormat::GREY;
  if (code == libcamera::formats::RGB888.fourcc()) return image::PixelFormat::BGR24;
  const auto format = image::from_fourcc(code);
  // V4L2's GREY and BGR3 codes mean nothing to libcamera.
  if (format == image::PixelFormat::GREY || format == image::PixelFormat::BGR24) return std::nullopt;
  return format;
}

}  // namespace divcam::capture
