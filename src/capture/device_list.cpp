#include "divcam/capture/device_list.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>

#include <algorithm>
#include <filesystem>

#include "divcam/core/error.hpp"
#include "v4l2/v4l2_formats.hpp"

namespace divcam::capture {
namespace {

namespace fs = std::filesystem;

// /dev/v4l/by-id/NAME -> /dev/videoN.
std::vector<std::pair<std::string, std::string>> by_id_links() {
  std::vector<std::pair<std::string, std::string>> links;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/dev/v4l/by-id", ec)) {
    const auto target = fs::canonical(entry.path(), ec);
    if (!ec) links.emplace_back(entry.path().string(), target.string());
  }
  std::sort(links.begin(), links.end());
  return links;
}

}  // namespace

std::vector<std::string> v4l2_device_nodes(const std::string& directory) {
  std::vector<std::pair<long, std::string>> nodes;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(directory, ec)) {
    const std::string name = entry.path().filename().string();
    if (!name.starts_with("video") || name.size() == 5) continue;
    const std::string number = name.substr(5);
    if (!std::all_of(number.begin(), number.end(), [](unsigned char c) { return std::isdigit(c); })) continue;
    nodes.emplace_back(std::stol(number), entry.path().string());
  }
  std::sort(nodes.begin(), nodes.end());
  std::vector<std::string> paths;
  for (auto& node : nodes) paths.push_back(std::move(node.second));
  return paths;
}

std::vector<V4l2DeviceDescription> list_v4l2_devices(V4l2Device& device, const std::vector<std::string>& paths) {
  const auto links = by_id_links();
  std::vector<V4l2DeviceDescription> devices;
  for (const auto& path : paths) {
    const int fd = device.open(path, O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) continue;
    v4l2_capability cap{};
    if (xioctl(device, fd, VIDIOC_QUERYCAP, &cap) == 0) {
      const auto caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
      if ((caps & V4L2_CAP_VIDEO_CAPTURE) && (caps & V4L2_CAP_STREAMING)) {
        V4l2DeviceDescription d;
        d.path = path;
        d.driver = reinterpret_cast<const char*>(cap.driver);
        d.card = reinterpret_cast<const char*>(cap.card);
        d.bus_info = reinterpret_cast<const char*>(cap.bus_info);
        d.formats = enumerate_formats(device, fd);
        for (const auto& [link, target] : links)
          if (target == path) d.by_id.push_back(link);
        devices.push_back(std::move(d));
      }
    }
    device.close(fd);
  }
  return devices;
}

DeviceList list_devices() {
  DeviceList list;
  list.v4l2 = list_v4l2_devices(*system_v4l2_device(), v4l2_device_nodes());
  try {
    list.libcamera = list_libcamera_cameras();
  } catch (const Error& e) {
    list.libcamera_error = e.what();
  }
  return list;
}

}  // namespace divcam::capture
