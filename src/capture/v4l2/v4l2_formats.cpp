#include "v4l2/v4l2_formats.hpp"

#include <linux/videodev2.h>

#include <algorithm>

namespace divcam::capture {
namespace {

double rate_of(const v4l2_fract& interval) {
  return interval.numerator == 0 ? 0.0
                                 : static_cast<double>(interval.denominator) / interval.numerator;
}

std::vector<double> enumerate_rates(V4l2Device& device, int fd, std::uint32_t fourcc, int width,
                                    int height) {
  std::vector<double> rates;
  v4l2_frmivalenum interval{};
  interval.pixel_format = fourcc;
  interval.width = static_cast<std::uint32_t>(width);
  interval.height = static_cast<std::uint32_t>(height);
  for (interval.index = 0; xioctl(device, fd, VIDIOC_ENUM_FRAMEINTERVALS, &interval) == 0;
       ++interval.index) {
    if (interval.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
      rates.push_back(rate_of(interval.discrete));
      continue;
    }
    // Stepwise/continuous: one entry describes the whole range.
    rates.push_back(rate_of(interval.stepwise.min));
    rates.push_back(rate_of(interval.stepwise.max));
    break;
  }
  std::sort(rates.begin(), rates.end(), std::greater<>());
  return rates;
}

}  // namespace

std::vector<V4l2FormatDescription> enumerate_formats(V4l2Device& device, int fd) {
  std::vector<V4l2FormatDescription> formats;
  v4l2_fmtdesc desc{};
  desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  for (desc.index = 0; xioctl(device, fd, VIDIOC_ENUM_FMT, &desc) == 0; ++desc.index) {
    V4l2FormatDescription format;
    format.fourcc = desc.pixelformat;
    format.description = reinterpret_cast<const char*>(desc.description);
    format.format = image::from_fourcc(desc.pixelformat);
    format.emulated = (desc.flags & V4L2_FMT_FLAG_EMULATED) != 0;

    v4l2_frmsizeenum size{};
    size.pixel_format = desc.pixelformat;
    for (size.index = 0; xioctl(device, fd, VIDIOC_ENUM_FRAMESIZES, &size) == 0; ++size.index) {
      if (size.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
        const int w = static_cast<int>(size.discrete.width), h = static_cast<int>(size.discrete.height);
        format.sizes.push_back({w, h, enumerate_rates(device, fd, desc.pixelformat, w, h)});
        continue;
      }
      const auto& s = size.stepwise;
      format.size_range = V4l2SizeRange{
          static_cast<int>(s.min_width),  static_cast<int>(s.max_width),
          static_cast<int>(s.step_width), static_cast<int>(s.min_height),
          static_cast<int>(s.max_height), static_cast<int>(s.step_height)};
      const int w = static_cast<int>(s.max_width), h = static_cast<int>(s.max_height);
      format.sizes.push_back({w, h, enumerate_rates(device, fd, desc.pixelformat, w, h)});
      break;
    }
    formats.push_back(std::move(format));
  }
  return formats;
}

}  // namespace divcam::capture
