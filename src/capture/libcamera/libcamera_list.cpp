#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>
#include <libcamera/control_ids.h>
#include <libcamera/property_ids.h>
#include <libcamera/stream.h>

#include "libcamera/libcamera_manager.hpp"
#include "divcam/capture/libcamera_source.hpp"

namespace divcam::capture {
namespace {

LibcameraCamera describe(libcamera::Camera& camera) {
  LibcameraCamera description;
  description.id = camera.id();
  description.model = camera.properties().get(libcamera::properties::Model).value_or("");
  const auto config = camera.generateConfiguration({libcamera::StreamRole::VideoRecording});
  if (config && !config->empty()) {
    const auto& formats = config->at(0).formats();
    for (const auto& pixel_format : formats.pixelformats()) {
      LibcameraStreamFormat format;
      format.pixel_format = pixel_format.toString();
      format.format = from_libcamera_fourcc(pixel_format.fourcc());
      for (const auto& size : formats.sizes(pixel_format))
        format.sizes.emplace_back(static_cast<int>(size.width), static_cast<int>(size.height));
      if (format.sizes.empty()) {  // a range only: its ends
        const auto range = formats.range(pixel_format);
        format.sizes = {{static_cast<int>(range.min.width), static_cast<int>(range.min.height)},
                        {static_cast<int>(range.max.width), static_cast<int>(range.max.height)}};
      }
      description.formats.push_back(std::move(format));
    }
  }
  const auto& controls = camera.controls();
  const auto limits = controls.find(&libcamera::controls::FrameDurationLimits);
  const auto scalar = [](const libcamera::ControlValue& v) {
    return !v.isArray() && v.type() == libcamera::ControlTypeInteger64;
  };
  if (limits != controls.end() && scalar(limits->second.min()) && scalar(limits->second.max())) {
    // Frame durations in microseconds.
    const auto shortest = limits->second.min().get<std::int64_t>();
    const auto longest = limits->second.max().get<std::int64_t>();
    if (shortest > 0) description.max_fps = 1e6 / static_cast<double>(shortest);
    if (longest > 0) description.min_fps = 1e6 / static_cast<double>(longest);
  }
  return description;
}

}  // namespace

std::vector<LibcameraCamera> list_libcamera_cameras() {
  const auto manager = shared_camera_manager();
  std::vector<LibcameraCamera> cameras;
  for (const auto& camera : manager->cameras()) cameras.push_back(describe(*camera));
  return cameras;
}

}  // namespace divcam::capture
