#include "emulated_v4l2_device.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <deque>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <thread>

#include "divcam/image/convert.hpp"
#include "divcam/image/frame.hpp"

namespace divcam::capture::testing {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::uint32_t kCapture = V4L2_BUF_TYPE_VIDEO_CAPTURE;
constexpr std::uint32_t kOffsetStep = 1u << 20;  // mmap cookies, page aligned
constexpr std::uint64_t kPatternPeriod = 16;
constexpr std::int64_t kNominalFrameNs = 1'000'000;

int fail(int error) {
  errno = error;
  return -1;
}

std::vector<EmulatedFormat> default_formats() {
  std::vector<EmulatedFormat> formats;
  for (const auto f : {image::PixelFormat::YUYV, image::PixelFormat::MJPEG, image::PixelFormat::UYVY,
                       image::PixelFormat::NV12, image::PixelFormat::YUV420, image::PixelFormat::GREY,
                       image::PixelFormat::BGR24})
    formats.push_back({f, {{32, 24}, {64, 48}}, {1000, 500, 30}});
  return formats;
}

std::vector<EmulatedControl> default_controls() {
  return {
      {V4L2_CID_BRIGHTNESS, "Brightness", V4L2_CTRL_TYPE_INTEGER, -64, 64, 1, 0, 0, {}},
      {V4L2_CID_GAIN, "Gain", V4L2_CTRL_TYPE_INTEGER, 0, 255, 1, 32, 0, {}},
      {V4L2_CID_WHITE_BALANCE_TEMPERATURE, "White Balance Temperature", V4L2_CTRL_TYPE_INTEGER, 2800,
       6500, 10, 4600, 0, {}},
      {V4L2_CID_CAMERA_CLASS, "Camera Controls", V4L2_CTRL_TYPE_CTRL_CLASS, 0, 0, 0, 0,
       V4L2_CTRL_FLAG_READ_ONLY | V4L2_CTRL_FLAG_WRITE_ONLY, {}},
      {V4L2_CID_EXPOSURE_AUTO, "Auto Exposure", V4L2_CTRL_TYPE_MENU, 0, 3, 1, V4L2_EXPOSURE_APERTURE_PRIORITY,
       0, {{V4L2_EXPOSURE_MANUAL, "Manual Mode"}, {V4L2_EXPOSURE_APERTURE_PRIORITY, "Aperture Priority Mode"}}},
      {V4L2_CID_EXPOSURE_ABSOLUTE, "Exposure Time, Absolute", V4L2_CTRL_TYPE_INTEGER, 3, 2047, 1, 156, 0, {}},
      {V4L2_CID_PAN_ABSOLUTE, "Pan, Absolute", V4L2_CTRL_TYPE_INTEGER, -36000, 36000, 3600, 0,
       V4L2_CTRL_FLAG_READ_ONLY, {}},
  };
}

std::size_t round_up(std::size_t value, std::size_t alignment) {
  return (value + alignment - 1) / alignment * alignment;
}

}  // namespace

cv::Mat test_pattern(cv::Size size, std::uint64_t frame) {
  const int level = 24 + static_cast<int>(frame % kPatternPeriod) * 12;
  cv::Mat bgr(size, CV_8UC3);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const int texture = ((x / 2 + y) % 8) * 3;
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<std::uint8_t>(level + texture),
                                          static_cast<std::uint8_t>(level),
                                          static_cast<std::uint8_t>(level + 21 - texture));
    }
  return bgr;
}

struct EmulatedV4l2Device::Instance {
  enum class State { user, queued, done };
  struct Buffer {
    std::vector<std::uint8_t> memory;
    State state = State::user;
    std::uint32_t bytesused = 0, flags = 0, sequence = 0;
    std::int64_t timestamp_ns = 0;
    int mapped = 0;
  };

  bool alive = true;
  v4l2_pix_format pix{};
  v4l2_fract timeperframe{1, 30};
  std::map<std::uint32_t, std::int64_t> values;
  std::vector<Buffer> buffers;
  std::deque<std::uint32_t> queued, done;
  int owner = -1;
  bool streaming = false, error = false, eio_pending = false;
  std::uint32_t sequence = 0;
  std::vector<std::vector<std::uint8_t>> rendered;  // laid out as the driver's buffers
  std::vector<cv::Mat> rendered_bgr;

  bool any_mapped() const {
    return std::any_of(buffers.begin(), buffers.end(), [](const Buffer& b) { return b.mapped > 0; });
  }
  std::size_t in_driver() const {
    return static_cast<std::size_t>(std::count_if(
        buffers.begin(), buffers.end(), [](const Buffer& b) { return b.state != State::user; }));
  }
  void stop() {
    streaming = error = eio_pending = false;
    queued.clear();
    done.clear();
    for (auto& b : buffers) b.state = State::user;
  }
};

EmulatedV4l2Device::EmulatedV4l2Device(EmulatedConfig config) : config_(std::move(config)) {
  if (config_.formats.empty()) config_.formats = default_formats();
  if (config_.controls.empty()) config_.controls = default_controls();
  std::sort(config_.controls.begin(), config_.controls.end(),
            [](const auto& a, const auto& b) { return a.id < b.id; });
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  // Whole microseconds: a v4l2_buffer carries its timestamp as a timeval.
  clock_base_ns_ = static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec / 1000 * 1000;
}

EmulatedV4l2Device::~EmulatedV4l2Device() = default;

void EmulatedV4l2Device::schedule(FaultEvent event) { faults_.emplace(event.at_frame, event); }

void EmulatedV4l2Device::unplug(std::chrono::milliseconds duration) {
  if (current_) current_->alive = false;
  current_.reset();
  absent_until_ = Clock::now() + duration;
}

bool EmulatedV4l2Device::unplugged_now() const { return !current_ && Clock::now() < absent_until_; }

EmulatedV4l2Device::Instance* EmulatedV4l2Device::present() {
  if (current_) return current_.get();
  if (unplugged_now()) return nullptr;
  // A freshly plugged device: the driver's default format, default control values.
  current_ = std::make_shared<Instance>();
  last_replug_ = absent_until_;
  stalled_until_ = {};
  const auto& first = config_.formats.front();
  v4l2_format fmt{};
  fmt.type = kCapture;
  fmt.fmt.pix.pixelformat = image::fourcc(first.format);
  fmt.fmt.pix.width = static_cast<std::uint32_t>(first.sizes.front().width);
  fmt.fmt.pix.height = static_cast<std::uint32_t>(first.sizes.front().height);
  Handle setup{current_, true};
  dispatch(setup, VIDIOC_S_FMT, &fmt);
  current_->timeperframe = {1, static_cast<std::uint32_t>(first.rates.front())};
  for (const auto& c : config_.controls) current_->values[c.id] = c.default_value;
  return current_.get();
}

EmulatedV4l2Device::Handle* EmulatedV4l2Device::handle(int fd) {
  const auto found = handles_.find(fd);
  return found == handles_.end() ? nullptr : &found->second;
}

int EmulatedV4l2Device::open(const std::string& path, int flags) {
  const bool known = path == config_.path ||
                     std::find(config_.aliases.begin(), config_.aliases.end(), path) != config_.aliases.end();
  if (!known || !present()) return fail(ENOENT);
  const int fd = next_fd_++;
  handles_[fd] = {current_, (flags & O_NONBLOCK) != 0};
  return fd;
}

int EmulatedV4l2Device::close(int fd) {
  Handle* h = handle(fd);
  if (!h) return fail(EBADF);
  Instance& d = *h->instance;
  if (d.owner == fd) {
    d.stop();
    if (!d.any_mapped()) d.buffers.clear();
    d.owner = -1;
  }
  handles_.erase(fd);
  return 0;
}

void* EmulatedV4l2Device::mmap(std::size_t length, int /*prot*/, int flags, int fd, off_t offset) {
  Handle* h = handle(fd);
  if (!h) return errno = EBADF, MAP_FAILED;
  Instance& d = *h->instance;
  if (!d.alive) return errno = ENODEV, MAP_FAILED;
  if (!(flags & MAP_SHARED)) return errno = EINVAL, MAP_FAILED;
  const auto index = static_cast<std::uint32_t>(offset / kOffsetStep);
  if (offset % kOffsetStep != 0 || index >= d.buffers.size() || length > d.buffers[index].memory.size())
    return errno = EINVAL, MAP_FAILED;
  ++d.buffers[index].mapped;
  void* address = d.buffers[index].memory.data();
  mappings_.emplace(address, Mapping{h->instance, index});
  return address;
}

int EmulatedV4l2Device::munmap(void* address, std::size_t /*length*/) {
  const auto found = mappings_.find(address);
  if (found == mappings_.end()) return fail(EINVAL);
  --found->second.instance->buffers[found->second.index].mapped;
  mappings_.erase(found);
  return 0;
}

int EmulatedV4l2Device::poll(pollfd* fds, nfds_t count, int timeout_ms) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(std::max(timeout_ms, 0));
  for (;;) {
    int ready = 0;
    for (nfds_t i = 0; i < count; ++i) {
      fds[i].revents = 0;
      Handle* h = handle(fds[i].fd);
      if (!h) {
        fds[i].revents = POLLNVAL;
      } else {
        Instance& d = *h->instance;
        if (d.alive && d.streaming && !d.error && d.in_driver() > 0 && (!d.done.empty() || produce(d)))
          fds[i].revents = static_cast<short>(fds[i].events & (POLLIN | POLLRDNORM));
        else if (!d.alive)
          fds[i].revents = POLLERR | POLLHUP;
        else if (!d.streaming || d.error || d.in_driver() == 0)  // nothing can ever arrive
          fds[i].revents = POLLERR;
      }
      if (fds[i].revents != 0) ++ready;
    }
    if (ready > 0 || Clock::now() >= deadline) return ready;
    // Nothing before the stall ends (the only way a live, streaming queue stays empty).
    std::this_thread::sleep_until(std::min(deadline, std::max(stalled_until_, Clock::now())));
  }
}

void EmulatedV4l2Device::render(Instance& d) {
  const auto format = *image::from_fourcc(d.pix.pixelformat);
  const cv::Size size(static_cast<int>(d.pix.width), static_cast<int>(d.pix.height));
  d.rendered.clear();
  d.rendered_bgr.clear();
  image::Frame frame;
  for (std::uint64_t k = 0; k < kPatternPeriod; ++k) {
    cv::Mat bgr = test_pattern(size, k);
    image::from_mat(bgr, format, frame);
    std::vector<std::uint8_t> laid_out;
    if (format == image::PixelFormat::MJPEG) {
      laid_out.assign(frame.bytes().begin(), frame.bytes().end());
    } else {
      // The driver's rows are bytesperline apart, the padding holds garbage. (NV12's UV
      // rows have the Y stride; YUV420 is never padded, see S_FMT.)
      laid_out.assign(d.pix.sizeimage, 0xEE);
      const bool planar = format == image::PixelFormat::NV12 || format == image::PixelFormat::YUV420;
      const int rows = planar ? size.height * 3 / 2 : size.height;
      for (int y = 0; y < rows; ++y)
        std::memcpy(laid_out.data() + static_cast<std::size_t>(y) * d.pix.bytesperline,
                    frame.bytes().data() + static_cast<std::size_t>(y) * frame.stride(), frame.stride());
      laid_out.resize(image::frame_bytes(format, size.width, size.height, d.pix.bytesperline));
    }
    d.rendered.push_back(std::move(laid_out));
    d.rendered_bgr.push_back(bgr);
  }
}

bool EmulatedV4l2Device::produce(Instance& d) {
  if (!d.alive || !d.streaming || d.error || d.queued.empty() || Clock::now() < stalled_until_) return false;
  bool error_flag = false, corrupt = false, truncate = false;
  const auto due = faults_.equal_range(produced_count_);
  std::vector<FaultEvent> events;
  for (auto it = due.first; it != due.second; ++it) events.push_back(it->second);
  faults_.erase(due.first, due.second);
  for (const auto& event : events) {
    switch (event.fault) {
      case Fault::unplug: unplug(event.duration); break;
      case Fault::stall: stalled_until_ = Clock::now() + event.duration; break;
      case Fault::queue_error: d.error = true; break;
      case Fault::dqbuf_eio: d.eio_pending = true; break;
      case Fault::drop: d.sequence += event.count; break;
      case Fault::error_flag: error_flag = true; break;
      case Fault::corrupt_mjpeg: corrupt = true; break;
      case Fault::truncate: truncate = true; break;
    }
  }
  if (!d.alive || d.error || Clock::now() < stalled_until_) return false;

  const std::uint32_t index = d.queued.front();
  d.queued.pop_front();
  auto& buffer = d.buffers[index];
  const std::size_t pattern = produced_count_ % kPatternPeriod;
  const auto& bytes = d.rendered[pattern];
  std::copy(bytes.begin(), bytes.end(), buffer.memory.begin());
  buffer.bytesused = static_cast<std::uint32_t>(bytes.size());
  if (corrupt && d.pix.pixelformat == V4L2_PIX_FMT_MJPEG) {
    std::uint32_t noise = 12345;
    for (std::size_t i = 2; i + 2 < bytes.size(); ++i) {
      noise = noise * 1103515245u + 12345u;
      buffer.memory[i] = static_cast<std::uint8_t>((noise >> 16) % 0xFF);  // never 0xFF: no markers
    }
  }
  if (truncate) buffer.bytesused /= 2;
  buffer.flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF |
                 (error_flag ? V4L2_BUF_FLAG_ERROR : 0u);
  buffer.sequence = d.sequence++;
  buffer.timestamp_ns = clock_base_ns_ + static_cast<std::int64_t>(produced_count_) * kNominalFrameNs;
  buffer.state = Instance::State::done;
  d.done.push_back(index);
  log_[buffer.timestamp_ns] = {buffer.sequence, d.rendered_bgr[pattern]};
  ++produced_count_;
  return true;
}

int EmulatedV4l2Device::dequeue(Handle& h, void* arg) {
  Instance& d = *h.instance;
  auto& b = *static_cast<v4l2_buffer*>(arg);
  if (b.type != kCapture || b.memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
  if (!d.streaming) return fail(EINVAL);
  while (d.done.empty() && !produce(d)) {
    if (!d.alive) return fail(ENODEV);
    if (d.error) return fail(EIO);
    if (h.nonblocking) return fail(EAGAIN);
    if (d.in_driver() == 0 || Clock::now() >= stalled_until_)
      throw std::logic_error("blocking VIDIOC_DQBUF with nothing that can arrive would hang forever");
    std::this_thread::sleep_until(stalled_until_);
  }
  if (d.error) return fail(EIO);
  const std::uint32_t index = d.done.front();
  d.done.pop_front();
  if (d.eio_pending) {  // the buffer stays with the driver until STREAMOFF
    d.eio_pending = false;
    d.buffers[index].state = Instance::State::queued;
    return fail(EIO);
  }
  auto& buffer = d.buffers[index];
  buffer.state = Instance::State::user;
  b.index = index;
  b.bytesused = buffer.bytesused;
  b.flags = buffer.flags | (buffer.mapped > 0 ? V4L2_BUF_FLAG_MAPPED : 0u);
  b.field = V4L2_FIELD_NONE;
  b.timestamp.tv_sec = buffer.timestamp_ns / 1'000'000'000;
  b.timestamp.tv_usec = (buffer.timestamp_ns % 1'000'000'000) / 1000;
  b.sequence = buffer.sequence;
  b.length = static_cast<std::uint32_t>(buffer.memory.size());
  b.m.offset = index * kOffsetStep;
  return 0;
}

int EmulatedV4l2Device::ioctl(int fd, unsigned long request, void* arg) {
  Handle* h = handle(fd);
  if (!h) return fail(EBADF);
  if (!h->instance->alive) return fail(ENODEV);
  return dispatch(*h, request, arg);
}

int EmulatedV4l2Device::dispatch(Handle& h, unsigned long request, void* arg) {
  Instance& d = *h.instance;
  const int fd = [&] {
    for (const auto& [number, other] : handles_)
      if (&other == &h) return number;
    return -1;
  }();
  const auto find_format = [&](std::uint32_t code) -> const EmulatedFormat* {
    for (const auto& f : config_.formats)
      if (image::fourcc(f.format) == code) return &f;
    return nullptr;
  };
  const auto find_control = [&](std::uint32_t id) -> const EmulatedControl* {
    for (const auto& c : config_.controls)
      if (c.id == id) return &c;
    return nullptr;
  };
  const auto owned = [&] { return d.owner == -1 || d.owner == fd; };

  switch (request) {
    case VIDIOC_QUERYCAP: {
      auto& cap = *static_cast<v4l2_capability*>(arg);
      cap = {};
      std::strncpy(reinterpret_cast<char*>(cap.driver), "emulated", sizeof cap.driver - 1);
      std::strncpy(reinterpret_cast<char*>(cap.card), config_.card.c_str(), sizeof cap.card - 1);
      std::strncpy(reinterpret_cast<char*>(cap.bus_info), "platform:emulated", sizeof cap.bus_info - 1);
      cap.version = 0x060100;
      cap.device_caps = config_.capture_capable ? V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING
                                                : V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING;
      cap.capabilities = cap.device_caps | V4L2_CAP_DEVICE_CAPS;
      return 0;
    }
    case VIDIOC_ENUM_FMT: {
      auto& desc = *static_cast<v4l2_fmtdesc*>(arg);
      if (desc.type != kCapture) return fail(EINVAL);
      const std::size_t listed = config_.formats.size() + (config_.extra_fourcc != 0 ? 1 : 0);
      if (desc.index >= listed) return fail(EINVAL);
      const std::uint32_t index = desc.index;
      desc = {};
      desc.index = index;
      desc.type = kCapture;
      const bool extra = index >= config_.formats.size();
      desc.pixelformat = extra ? config_.extra_fourcc : image::fourcc(config_.formats[index].format);
      const std::string name = extra ? "Vendor format" : std::string(image::name(config_.formats[index].format));
      std::strncpy(reinterpret_cast<char*>(desc.description), name.c_str(), sizeof desc.description - 1);
      if (!extra && config_.formats[index].format == image::PixelFormat::MJPEG) desc.flags = V4L2_FMT_FLAG_COMPRESSED;
      return 0;
    }
    case VIDIOC_ENUM_FRAMESIZES: {
      auto& size = *static_cast<v4l2_frmsizeenum*>(arg);
      const EmulatedFormat* f = find_format(size.pixel_format);
      if (!f || size.index >= f->sizes.size()) return fail(EINVAL);
      size.type = V4L2_FRMSIZE_TYPE_DISCRETE;
      size.discrete = {static_cast<std::uint32_t>(f->sizes[size.index].width),
                       static_cast<std::uint32_t>(f->sizes[size.index].height)};
      return 0;
    }
    case VIDIOC_ENUM_FRAMEINTERVALS: {
      auto& interval = *static_cast<v4l2_frmivalenum*>(arg);
      const EmulatedFormat* f = find_format(interval.pixel_format);
      const bool has_size = f && std::any_of(f->sizes.begin(), f->sizes.end(), [&](const cv::Size& s) {
        return s.width == static_cast<int>(interval.width) && s.height == static_cast<int>(interval.height);
      });
      if (!has_size || interval.index >= f->rates.size()) return fail(EINVAL);
      interval.type = V4L2_FRMIVAL_TYPE_DISCRETE;
      interval.discrete = {1, static_cast<std::uint32_t>(f->rates[interval.index])};
      return 0;
    }
    case VIDIOC_G_FMT: {
      auto& fmt = *static_cast<v4l2_format*>(arg);
      if (fmt.type != kCapture) return fail(EINVAL);
      fmt.fmt.pix = d.pix;
      return 0;
    }
    case VIDIOC_S_FMT:
    case VIDIOC_TRY_FMT: {
      auto& fmt = *static_cast<v4l2_format*>(arg);
      if (fmt.type != kCapture) return fail(EINVAL);
      if (request == VIDIOC_S_FMT && !d.buffers.empty()) return fail(EBUSY);
      // Never fails for an unsupported request: the nearest the hardware can do.
      const EmulatedFormat* f = find_format(fmt.fmt.pix.pixelformat);
      if (!f) f = &config_.formats.front();
      const cv::Size asked(static_cast<int>(fmt.fmt.pix.width), static_cast<int>(fmt.fmt.pix.height));
      const cv::Size size = *std::min_element(f->sizes.begin(), f->sizes.end(), [&](const auto& a, const auto& b) {
        return std::abs(a.width - asked.width) + std::abs(a.height - asked.height) <
               std::abs(b.width - asked.width) + std::abs(b.height - asked.height);
      });
      v4l2_pix_format pix{};
      pix.pixelformat = image::fourcc(f->format);
      pix.width = static_cast<std::uint32_t>(size.width);
      pix.height = static_cast<std::uint32_t>(size.height);
      pix.field = V4L2_FIELD_NONE;
      pix.colorspace = V4L2_COLORSPACE_SRGB;
      if (f->format == image::PixelFormat::MJPEG) {
        pix.sizeimage = static_cast<std::uint32_t>(size.area() * 3 + 4096);
      } else {
        const std::size_t alignment = f->format == image::PixelFormat::YUV420 ? 1 : config_.stride_alignment;
        pix.bytesperline = static_cast<std::uint32_t>(round_up(image::min_stride(f->format, size.width), alignment));
        pix.sizeimage = static_cast<std::uint32_t>(
            image::frame_bytes(f->format, size.width, size.height, pix.bytesperline));
      }
      fmt.fmt.pix = pix;
      if (request == VIDIOC_S_FMT) {
        d.pix = pix;
        if (std::find(f->rates.begin(), f->rates.end(), static_cast<int>(d.timeperframe.denominator)) == f->rates.end())
          d.timeperframe = {1, static_cast<std::uint32_t>(f->rates.front())};
      }
      return 0;
    }
    case VIDIOC_G_PARM:
    case VIDIOC_S_PARM: {
      auto& parm = *static_cast<v4l2_streamparm*>(arg);
      if (parm.type != kCapture) return fail(EINVAL);
      if (request == VIDIOC_S_PARM) {
        const auto& asked = parm.parm.capture.timeperframe;
        if (asked.numerator != 0 && asked.denominator != 0) {
          const double fps = static_cast<double>(asked.denominator) / asked.numerator;
          const auto& rates = find_format(d.pix.pixelformat)->rates;
          const int nearest = *std::min_element(rates.begin(), rates.end(), [&](int a, int b) {
            return std::abs(a - fps) < std::abs(b - fps);
          });
          d.timeperframe = {1, static_cast<std::uint32_t>(nearest)};
        }
      }
      parm.parm.capture = {};
      parm.parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
      parm.parm.capture.timeperframe = d.timeperframe;
      return 0;
    }
    case VIDIOC_REQBUFS: {
      auto& req = *static_cast<v4l2_requestbuffers*>(arg);
      if (req.type != kCapture || req.memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
      if (!owned()) return fail(EBUSY);
      if (d.streaming || d.any_mapped()) return fail(EBUSY);
      d.stop();
      d.buffers.clear();
      if (req.count == 0) {
        d.owner = -1;
        return 0;
      }
      req.count = std::clamp(req.count, config_.min_buffers, config_.max_buffers);
      d.buffers.resize(req.count);
      for (auto& b : d.buffers) b.memory.assign(d.pix.sizeimage, 0);
      d.owner = fd;
      req.capabilities = V4L2_BUF_CAP_SUPPORTS_MMAP;
      return 0;
    }
    case VIDIOC_QUERYBUF: {
      auto& b = *static_cast<v4l2_buffer*>(arg);
      if (b.type != kCapture || b.memory != V4L2_MEMORY_MMAP || b.index >= d.buffers.size()) return fail(EINVAL);
      const auto& buffer = d.buffers[b.index];
      b.length = static_cast<std::uint32_t>(buffer.memory.size());
      b.m.offset = b.index * kOffsetStep;
      b.flags = (buffer.state == Instance::State::queued ? V4L2_BUF_FLAG_QUEUED : 0u) |
                (buffer.state == Instance::State::done ? V4L2_BUF_FLAG_DONE : 0u) |
                (buffer.mapped > 0 ? V4L2_BUF_FLAG_MAPPED : 0u);
      return 0;
    }
    case VIDIOC_QBUF: {
      auto& b = *static_cast<v4l2_buffer*>(arg);
      if (b.type != kCapture || b.memory != V4L2_MEMORY_MMAP || b.index >= d.buffers.size()) return fail(EINVAL);
      if (d.owner != fd) return fail(EBUSY);
      if (d.buffers[b.index].state != Instance::State::user) return fail(EINVAL);  // queued twice
      d.buffers[b.index].state = Instance::State::queued;
      d.queued.push_back(b.index);
      return 0;
    }
    case VIDIOC_DQBUF:
      if (d.owner != fd) return fail(EBUSY);
      return dequeue(h, arg);
    case VIDIOC_STREAMON:
    case VIDIOC_STREAMOFF: {
      if (*static_cast<int*>(arg) != static_cast<int>(kCapture)) return fail(EINVAL);
      if (!owned()) return fail(EBUSY);
      if (request == VIDIOC_STREAMOFF) {
        d.stop();  // every buffer back to the application, the error state cleared
        return 0;
      }
      if (d.buffers.empty()) return fail(EINVAL);
      if (!d.streaming) {
        d.streaming = true;
        d.sequence = 0;
        render(d);
      }
      return 0;
    }
    case VIDIOC_QUERYCTRL: {
      auto& q = *static_cast<v4l2_queryctrl*>(arg);
      const bool next = (q.id & V4L2_CTRL_FLAG_NEXT_CTRL) != 0;
      const std::uint32_t id = q.id & ~(V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND);
      const EmulatedControl* c = nullptr;
      for (const auto& candidate : config_.controls)
        if (next ? candidate.id > id : candidate.id == id) {
          c = &candidate;
          break;
        }
      if (!c) return fail(EINVAL);
      q = {};
      q.id = c->id;
      q.type = c->type;
      std::strncpy(reinterpret_cast<char*>(q.name), c->name.c_str(), sizeof q.name - 1);
      q.minimum = static_cast<std::int32_t>(c->minimum);
      q.maximum = static_cast<std::int32_t>(c->maximum);
      q.step = static_cast<std::int32_t>(c->step);
      q.default_value = static_cast<std::int32_t>(c->default_value);
      q.flags = c->flags;
      if (c->id == V4L2_CID_EXPOSURE_ABSOLUTE && d.values[V4L2_CID_EXPOSURE_AUTO] != V4L2_EXPOSURE_MANUAL)
        q.flags |= V4L2_CTRL_FLAG_INACTIVE;
      return 0;
    }
    case VIDIOC_QUERYMENU: {
      auto& m = *static_cast<v4l2_querymenu*>(arg);
      const EmulatedControl* c = find_control(m.id);
      if (!c || c->type != V4L2_CTRL_TYPE_MENU) return fail(EINVAL);
      for (const auto& item : c->menu)
        if (item.index == static_cast<std::int64_t>(m.index)) {
          std::strncpy(reinterpret_cast<char*>(m.name), item.name.c_str(), sizeof m.name - 1);
          return 0;
        }
      return fail(EINVAL);
    }
    case VIDIOC_G_CTRL:
    case VIDIOC_S_CTRL: {
      auto& control = *static_cast<v4l2_control*>(arg);
      const EmulatedControl* c = find_control(control.id);
      if (!c || c->type == V4L2_CTRL_TYPE_CTRL_CLASS) return fail(EINVAL);
      if (request == VIDIOC_G_CTRL) {
        control.value = static_cast<std::int32_t>(d.values[c->id]);
        return 0;
      }
      if (c->flags & V4L2_CTRL_FLAG_READ_ONLY) return fail(EACCES);
      if (control.value < c->minimum || control.value > c->maximum) return fail(ERANGE);
      if (c->type == V4L2_CTRL_TYPE_MENU &&
          std::none_of(c->menu.begin(), c->menu.end(), [&](const auto& item) { return item.index == control.value; }))
        return fail(EINVAL);
      d.values[c->id] = control.value;
      return 0;
    }
    default:
      return fail(ENOTTY);
  }
}

const EmulatedV4l2Device::Produced* EmulatedV4l2Device::produced(std::int64_t timestamp_ns) const {
  const auto found = log_.find(timestamp_ns);
  return found == log_.end() ? nullptr : &found->second;
}

std::size_t EmulatedV4l2Device::buffers_allocated() const { return current_ ? current_->buffers.size() : 0; }
std::size_t EmulatedV4l2Device::buffers_in_driver() const { return current_ ? current_->in_driver() : 0; }
std::int64_t EmulatedV4l2Device::control_value(std::uint32_t id) const {
  return current_ ? current_->values.at(id) : 0;
}

}  // namespace divcam::capture::testing
