// `divcam devices`: the V4L2 and libcamera cameras of this machine and what they stream.
#include <cstdio>
#include <memory>

#include "command.hpp"
#include "divcam/capture/device_list.hpp"
#include "divcam/image/pixel_format.hpp"
#include "output.hpp"

namespace divcam::cli {
namespace {

using capture::DeviceList;

std::string rates_text(const std::vector<double>& fps) {
  std::string text;
  for (const double f : fps) {
    char rate[32];
    std::snprintf(rate, sizeof rate, "%s%g", text.empty() ? "" : " ", f);
    text += rate;
  }
  return text.empty() ? "rate not reported" : text + " fps";
}

nlohmann::json v4l2_json(const capture::V4l2DeviceDescription& d) {
  nlohmann::json formats = nlohmann::json::array();
  for (const auto& f : d.formats) {
    nlohmann::json sizes = nlohmann::json::array();
    for (const auto& s : f.sizes) sizes.push_back({{"width", s.width}, {"height", s.height}, {"fps", s.fps}});
    formats.push_back({{"fourcc", image::fourcc_text(f.fourcc)}, {"description", f.description},
                       {"handled", f.format.has_value()}, {"emulated", f.emulated}, {"sizes", sizes},
                       {"stepwise", f.size_range.has_value()}});
  }
  return {{"backend", "v4l2"}, {"uri", "v4l2:" + d.path}, {"path", d.path}, {"by_id", d.by_id},
          {"card", d.card}, {"driver", d.driver}, {"bus_info", d.bus_info}, {"formats", formats}};
}

nlohmann::json libcamera_json(const capture::LibcameraCamera& c, std::size_t index) {
  nlohmann::json formats = nlohmann::json::array();
  for (const auto& f : c.formats) {
    nlohmann::json sizes = nlohmann::json::array();
    for (const auto& [w, h] : f.sizes) sizes.push_back({{"width", w}, {"height", h}});
    formats.push_back({{"format", f.pixel_format}, {"handled", f.format.has_value()}, {"sizes", sizes}});
  }
  return {{"backend", "libcamera"}, {"uri", "libcamera:" + std::to_string(index)}, {"id", c.id},
          {"model", c.model}, {"min_fps", c.min_fps}, {"max_fps", c.max_fps}, {"formats", formats}};
}

void print_text(const DeviceList& list) {
  for (const auto& d : list.v4l2) {
    std::printf("v4l2:%s  %s (%s, %s)\n", d.path.c_str(), d.card.c_str(), d.driver.c_str(), d.bus_info.c_str());
    for (const auto& link : d.by_id) std::printf("  also v4l2:by-id:%s\n", link.substr(link.rfind('/') + 1).c_str());
    for (const auto& f : d.formats) {
      std::printf("  %-6s %s%s%s\n", image::fourcc_text(f.fourcc).c_str(), f.description.c_str(),
                  f.emulated ? " (converted by libv4l)" : "", f.format ? "" : " (not handled by divcam)");
      if (f.size_range)
        std::printf("    %dx%d to %dx%d in steps of %dx%d\n", f.size_range->min_width, f.size_range->min_height,
                    f.size_range->max_width, f.size_range->max_height, f.size_range->step_width,
                    f.size_range->step_height);
      for (const auto& s : f.sizes) std::printf("    %dx%d: %s\n", s.width, s.height, rates_text(s.fps).c_str());
    }
  }
  for (std::size_t i = 0; i < list.libcamera.size(); ++i) {
    const auto& c = list.libcamera[i];
    std::printf("libcamera:%zu  %s (id %s)", i, c.model.c_str(), c.id.c_str());
    if (c.max_fps > 0) std::printf(", %g to %g fps", c.min_fps, c.max_fps);
    std::printf("\n");
    for (const auto& f : c.formats) {
      std::printf("  %-8s%s\n   ", f.pixel_format.c_str(), f.format ? "" : " (not handled by divcam)");
      for (const auto& [w, h] : f.sizes) std::printf(" %dx%d", w, h);
      std::printf("\n");
    }
  }
  if (list.v4l2.empty() && list.libcamera.empty())
    std::printf("No camera found: no V4L2 capture device (/dev/video*) and %s.\n",
                list.libcamera_error.empty() ? "no libcamera camera" : list.libcamera_error.c_str());
  else if (!list.libcamera_error.empty())
    std::fprintf(stderr, "divcam devices: %s\n", list.libcamera_error.c_str());
}

int run_devices(bool json) {
  const DeviceList list = capture::list_devices();
  if (!json) {
    print_text(list);
    return 0;
  }
  for (const auto& d : list.v4l2) print_json_line(v4l2_json(d));
  for (std::size_t i = 0; i < list.libcamera.size(); ++i) print_json_line(libcamera_json(list.libcamera[i], i));
  nlohmann::json summary{{"cameras", list.v4l2.size() + list.libcamera.size()},
                         {"v4l2", list.v4l2.size()},
                         {"libcamera", list.libcamera.size()}};
  if (!list.libcamera_error.empty()) summary["libcamera_error"] = list.libcamera_error;
  print_json_line(summary);
  return 0;
}

const CommandRegistration registration{
    "devices", "List the V4L2 and libcamera cameras with their formats, sizes and frame rates",
    [](CLI::App& app) {
      auto json = std::make_shared<bool>(false);
      app.add_flag("--json", *json, "one JSON object per camera, then a summary object, on stdout");
      return [json] { return run_devices(*json); };
    }};

}  // namespace
}  // namespace divcam::cli
