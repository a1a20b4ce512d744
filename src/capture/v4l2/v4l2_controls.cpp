#include "v4l2/v4l2_controls.hpp"

#include <linux/videodev2.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>

#include "divcam/core/error.hpp"

namespace divcam::capture {
namespace {

bool settable_type(std::uint32_t type) {
  return type == V4L2_CTRL_TYPE_INTEGER || type == V4L2_CTRL_TYPE_BOOLEAN ||
         type == V4L2_CTRL_TYPE_MENU || type == V4L2_CTRL_TYPE_INTEGER_MENU;
}

bool is_menu(std::uint32_t type) {
  return type == V4L2_CTRL_TYPE_MENU || type == V4L2_CTRL_TYPE_INTEGER_MENU;
}

std::string menu_entries(V4l2Device& device, int fd, const V4l2Control& control) {
  std::string entries;
  v4l2_querymenu item{};
  item.id = control.id;
  for (std::int64_t i = control.minimum; i <= control.maximum; ++i) {
    item.index = static_cast<std::uint32_t>(i);
    if (xioctl(device, fd, VIDIOC_QUERYMENU, &item) != 0) continue;
    if (!entries.empty()) entries += ", ";
    entries += std::to_string(i);
    if (control.type == V4L2_CTRL_TYPE_MENU)
      entries += std::string(" (") + reinterpret_cast<const char*>(item.name) + ")";
  }
  return entries;
}

// Throws when `value` is not a value the driver accepts for `control`.
void check_value(V4l2Device& device, int fd, const V4l2Control& control, std::int64_t value,
                 const std::string& where) {
  const std::string what = "V4L2 control '" + control.key + "' = " + std::to_string(value) + " on " + where;
  if (control.flags & V4L2_CTRL_FLAG_READ_ONLY) throw Error(what + ": the control is read-only");
  if (!settable_type(control.type))
    throw Error(what + ": controls of V4L2 type " + std::to_string(control.type) +
                " cannot be set (integer, boolean and menu controls can)");
  if (value < control.minimum || value > control.maximum)
    throw Error(what + " is outside the driver's range [" + std::to_string(control.minimum) + ", " +
                std::to_string(control.maximum) + "]");
  if (!is_menu(control.type) && control.step > 1 && (value - control.minimum) % control.step != 0)
    throw Error(what + " is off the driver's step: allowed are " + std::to_string(control.minimum) +
                " + k * " + std::to_string(control.step));
  if (is_menu(control.type)) {
    v4l2_querymenu item{};
    item.id = control.id;
    item.index = static_cast<std::uint32_t>(value);
    if (xioctl(device, fd, VIDIOC_QUERYMENU, &item) != 0)
      throw Error(what + " is not a menu entry; the entries are " + menu_entries(device, fd, control));
  }
}

}  // namespace

std::string control_key(std::string_view name) {
  std::string key;
  bool separate = false;
  for (const char c : name) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      if (separate) key += '_';
      separate = false;
      key += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else if (!key.empty()) {
      separate = true;
    }
  }
  return key;
}

std::vector<V4l2Control> query_controls(V4l2Device& device, int fd) {
  std::vector<V4l2Control> controls;
  v4l2_queryctrl query{};
  query.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  while (xioctl(device, fd, VIDIOC_QUERYCTRL, &query) == 0) {
    if (query.type != V4L2_CTRL_TYPE_CTRL_CLASS && !(query.flags & V4L2_CTRL_FLAG_DISABLED)) {
      V4l2Control control;
      control.id = query.id;
      control.name = reinterpret_cast<const char*>(query.name);
      control.key = control_key(control.name);
      control.type = query.type;
      control.minimum = query.minimum;
      control.maximum = query.maximum;
      control.step = query.step;
      control.default_value = query.default_value;
      control.flags = query.flags;
      controls.push_back(std::move(control));
    }
    query.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }
  return controls;
}

std::optional<std::int64_t> get_control(V4l2Device& device, int fd, std::uint32_t id) {
  v4l2_control control{};
  control.id = id;
  if (xioctl(device, fd, VIDIOC_G_CTRL, &control) != 0) return std::nullopt;
  return control.value;
}

void apply_controls(V4l2Device& device, int fd, const std::map<std::string, std::int64_t>& requested,
                    const std::string& where) {
  if (requested.empty()) return;
  const auto controls = query_controls(device, fd);
  for (const auto& [key, value] : requested) {
    const auto found = std::find_if(controls.begin(), controls.end(),
                                    [&key = key](const V4l2Control& c) { return c.key == key; });
    if (found == controls.end()) {
      std::string names;
      for (const auto& c : controls) names += (names.empty() ? "" : ", ") + c.key;
      throw Error("unknown V4L2 control '" + key + "' on " + where + "; the driver has: " +
                  (names.empty() ? "no controls" : names));
    }
    check_value(device, fd, *found, value, where);
  }
  for (const auto& control : controls) {
    const auto wanted = requested.find(control.key);
    if (wanted == requested.end()) continue;
    v4l2_control set{};
    set.id = control.id;
    set.value = static_cast<std::int32_t>(wanted->second);
    if (xioctl(device, fd, VIDIOC_S_CTRL, &set) != 0)
      throw Error("setting V4L2 control '" + control.key + "' = " + std::to_string(wanted->second) +
                  " on " + where + " failed: " + std::strerror(errno));
    const auto granted = get_control(device, fd, control.id);
    if (granted && *granted != wanted->second)
      spdlog::warn("{}: control '{}' asked {} but the driver holds {}{}", where, control.key,
                   wanted->second, *granted,
                   (control.flags & V4L2_CTRL_FLAG_INACTIVE) ? " (inactive: an automatic mode overrides it)" : "");
  }
}

}  // namespace divcam::capture
