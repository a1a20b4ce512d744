#include "v4l2/v4l2_source.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <spdlog/spdlog.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstring>
#include <ctime>
#include <functional>
#include <thread>

#include "v4l2/v4l2_controls.hpp"
#include "v4l2/v4l2_formats.hpp"
#include "v4l2/v4l2_mjpeg.hpp"
#include "divcam/core/error.hpp"
#include "divcam/image/pixel_format.hpp"

namespace divcam::capture {
namespace {

using std::chrono::milliseconds;

// Used when the driver reports no frame interval: slow enough for any camera.
constexpr std::chrono::microseconds kFallbackInterval{200'000};
constexpr std::uint32_t kCapture = V4L2_BUF_TYPE_VIDEO_CAPTURE;

std::string errno_text(int error) { return std::strerror(error); }

int poll_ms(std::chrono::steady_clock::duration wait) {
  const auto ms = std::chrono::ceil<milliseconds>(wait).count();
  return static_cast<int>(std::clamp<long long>(ms, 0, INT_MAX));
}

std::int64_t monotonic_now_ns() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
}

std::string list_formats(const std::vector<V4l2FormatDescription>& formats) {
  std::string text;
  for (const auto& f : formats)
    text += (text.empty() ? "" : ", ") + image::fourcc_text(f.fourcc) + " (" + f.description + ")";
  return text.empty() ? "no formats" : text;
}

// The format to ask for: the requested one, else the driver's current one when divcam
// handles it, else the first native (then emulated) format divcam handles.
std::uint32_t choose_fourcc(const V4l2Options& options, std::uint32_t current,
                            const std::vector<V4l2FormatDescription>& formats) {
  const auto offered = [&](std::uint32_t code) {
    return std::any_of(formats.begin(), formats.end(), [&](const auto& f) { return f.fourcc == code; });
  };
  if (options.format) {
    const auto code = image::fourcc(*options.format);
    if (!offered(code))
      throw Error(options.path + " does not offer " + std::string(image::name(*options.format)) +
                  "; it offers " + list_formats(formats));
    return code;
  }
  if (image::from_fourcc(current) && offered(current)) return current;
  for (const bool emulated : {false, true})
    for (const auto& f : formats)
      if (f.format && f.emulated == emulated) return f.fourcc;
  throw Error(options.path + " offers none of the formats divcam handles (" + image::format_names() + "); it offers " +
              list_formats(formats));
}

// Puts a dequeued buffer back into the driver's queue when the scope ends, whatever
// path leaves it (a delivered frame, a corrupt one, an exception).
class RequeueOnExit {
 public:
  RequeueOnExit(std::function<bool(std::uint32_t)> queue, std::uint32_t index, int& error)
      : queue_(std::move(queue)), index_(index), error_(error) {}
  ~RequeueOnExit() {
    if (!queue_(index_)) error_ = errno;
  }
  RequeueOnExit(const RequeueOnExit&) = delete;
  RequeueOnExit& operator=(const RequeueOnExit&) = delete;

 private:
  std::function<bool(std::uint32_t)> queue_;
  std::uint32_t index_;
  int& error_;
};

}  // namespace

ReconnectBackoff::ReconnectBackoff(milliseconds initial, milliseconds max)
    : initial_(std::max(initial, milliseconds{1})), max_(std::max(max, initial_)), next_(initial_) {}

milliseconds ReconnectBackoff::next() {
  const auto delay = next_;
  next_ = std::min(next_ * 2, max_);
  return delay;
}

V4l2Source::V4l2Source(V4l2Options options, std::shared_ptr<V4l2Device> device)
    : options_(std::move(options)),
      device_(std::move(device)),
      backoff_(options_.reconnect_initial, options_.reconnect_max) {
  if (options_.buffer_count == 0) throw Error("V4L2 buffer count must be at least 1");
  if (!(options_.stall_intervals > 0.0)) throw Error("V4L2 stall_intervals must be positive");
  open_and_stream();
}

V4l2Source::~V4l2Source() { close_device(); }

SourceInfo V4l2Source::info() const {
  const bool decoded = granted_.format == image::PixelFormat::MJPEG && options_.decode_mjpeg;
  SourceInfo info;
  info.uri = "v4l2:" + options_.path;
  info.backend = "v4l2";
  info.format = decoded ? image::PixelFormat::BGR24 : granted_.format;
  info.width = granted_.width;
  info.height = granted_.height;
  info.fps = granted_.fps;
  info.metadata = {{"v4l2.driver", granted_.driver},
                   {"v4l2.card", granted_.card},
                   {"v4l2.bus_info", granted_.bus_info},
                   {"v4l2.pixel_format", std::string(image::name(granted_.format))}};
  return info;
}

void V4l2Source::open_and_stream() {
  fd_ = device_->open(options_.path, O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) throw Error("cannot open V4L2 device " + options_.path + ": " + errno_text(errno));
  try {
    negotiate();
    start_buffers();
  } catch (...) {
    close_device();
    throw;
  }
}

void V4l2Source::negotiate() {
  check_capabilities();
  negotiate_format();
  negotiate_rate();
  apply_controls(*device_, fd_, options_.controls, options_.path);
  derive_stall_timeout();
}

void V4l2Source::check_capabilities() {
  const std::string& path = options_.path;
  v4l2_capability cap{};
  if (xioctl(*device_, fd_, VIDIOC_QUERYCAP, &cap) != 0)
    throw Error(path + " is not a V4L2 device (VIDIOC_QUERYCAP: " + errno_text(errno) + ")");
  const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  granted_.driver = reinterpret_cast<const char*>(cap.driver);
  granted_.card = reinterpret_cast<const char*>(cap.card);
  granted_.bus_info = reinterpret_cast<const char*>(cap.bus_info);
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE))
    throw Error(path + " (" + granted_.card + ") is not a single-planar video capture node "
                "(metadata, output and multi-planar nodes are not supported)");
  if (!(caps & V4L2_CAP_STREAMING)) throw Error(path + " (" + granted_.card + ") has no streaming I/O");
}

void V4l2Source::negotiate_format() {
  const std::string& path = options_.path;
  const auto formats = enumerate_formats(*device_, fd_);
  v4l2_format fmt{};
  fmt.type = kCapture;
  if (xioctl(*device_, fd_, VIDIOC_G_FMT, &fmt) != 0)
    throw Error(path + ": VIDIOC_G_FMT failed: " + errno_text(errno));
  const std::uint32_t wanted = choose_fourcc(options_, fmt.fmt.pix.pixelformat, formats);
  fmt.fmt.pix.pixelformat = wanted;
  if (options_.width > 0) fmt.fmt.pix.width = static_cast<std::uint32_t>(options_.width);
  if (options_.height > 0) fmt.fmt.pix.height = static_cast<std::uint32_t>(options_.height);
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  fmt.fmt.pix.bytesperline = 0;  // the driver's minimum
  fmt.fmt.pix.sizeimage = 0;
  const std::uint32_t asked_width = fmt.fmt.pix.width, asked_height = fmt.fmt.pix.height;
  if (xioctl(*device_, fd_, VIDIOC_S_FMT, &fmt) != 0)
    throw Error(path + ": VIDIOC_S_FMT " + image::fourcc_text(wanted) + " failed: " + errno_text(errno) +
                (errno == EBUSY ? " (the device is streaming for another process)" : ""));

  // S_FMT adjusts rather than fails: report what the driver granted.
  const auto& pix = fmt.fmt.pix;
  const auto format = image::from_fourcc(pix.pixelformat);
  if (!format)
    throw Error(path + ": asked for " + image::fourcc_text(wanted) + ", the driver switched to " +
                image::fourcc_text(pix.pixelformat) + ", which divcam does not handle");
  granted_.format = *format;
  granted_.width = static_cast<int>(pix.width);
  granted_.height = static_cast<int>(pix.height);
  granted_.stride = pix.bytesperline != 0 ? pix.bytesperline : image::min_stride(*format, granted_.width);
  granted_.image_size = pix.sizeimage;
  if (pix.pixelformat != wanted || pix.width != asked_width || pix.height != asked_height)
    spdlog::info("{}: asked {} {}x{}, the driver granted {} {}x{}", path, image::fourcc_text(wanted), asked_width,
                 asked_height, image::fourcc_text(pix.pixelformat), pix.width, pix.height);
  if (granted_.width <= 0 || granted_.height <= 0)
    throw Error(path + ": the driver granted an empty frame size");
  if (!image::is_compressed(*format)) {
    if (granted_.stride < image::min_stride(*format, granted_.width))
      throw Error(path + ": the driver's bytesperline " + std::to_string(granted_.stride) +
                  " is below the minimum for " + std::string(image::name(*format)));
    const auto need = image::frame_bytes(*format, granted_.width, granted_.height, granted_.stride);
    if (granted_.image_size < need)
      throw Error(path + ": the driver's sizeimage " + std::to_string(granted_.image_size) +
                  " is below the " + std::to_string(need) + " bytes of a frame");
  }
}

void V4l2Source::negotiate_rate() {
  const std::string& path = options_.path;
  v4l2_streamparm parm{};
  parm.type = kCapture;
  const bool has_parm = xioctl(*device_, fd_, VIDIOC_G_PARM, &parm) == 0;
  if (options_.fps > 0.0) {
    if (has_parm && (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
      parm.parm.capture.timeperframe = {1000, static_cast<std::uint32_t>(std::lround(options_.fps * 1000.0))};
      if (xioctl(*device_, fd_, VIDIOC_S_PARM, &parm) != 0)
        throw Error(path + ": VIDIOC_S_PARM failed: " + errno_text(errno));
    } else {
      spdlog::warn("{}: the driver cannot set the frame rate; asked {} fps", path, options_.fps);
    }
  }
  const auto& interval = parm.parm.capture.timeperframe;
  granted_.fps = has_parm && interval.numerator != 0 && interval.denominator != 0
                     ? static_cast<double>(interval.denominator) / interval.numerator
                     : 0.0;
  if (options_.fps > 0.0 && std::abs(granted_.fps - options_.fps) > 0.01)
    spdlog::info("{}: asked {} fps, the driver granted {} fps", path, options_.fps, granted_.fps);
}

// The stall threshold: a frame takes the longer of its interval and its exposure.
void V4l2Source::derive_stall_timeout() {
  granted_.exposure = std::chrono::microseconds{0};
  for (const auto& control : query_controls(*device_, fd_))
    if (control.key == "exposure_time_absolute")  // in units of 100 us
      granted_.exposure = std::chrono::microseconds{100 * get_control(*device_, fd_, control.id).value_or(0)};
  const auto frame_interval = granted_.fps > 0.0
      ? std::chrono::microseconds{std::lround(1e6 / granted_.fps)} : kFallbackInterval;
  const auto frame_time = std::max(frame_interval, granted_.exposure);
  granted_.stall_timeout = std::chrono::ceil<milliseconds>(frame_time * options_.stall_intervals) +
                           options_.stall_slack;
}

void V4l2Source::start_buffers() {
  const std::string& path = options_.path;
  v4l2_requestbuffers request{};
  request.count = options_.buffer_count;
  request.type = kCapture;
  request.memory = V4L2_MEMORY_MMAP;
  if (xioctl(*device_, fd_, VIDIOC_REQBUFS, &request) != 0)
    throw Error(path + ": VIDIOC_REQBUFS failed: " + errno_text(errno) +
                (errno == EINVAL ? " (the driver has no mmap streaming)" : ""));
  if (request.count == 0) throw Error(path + ": the driver granted no buffers");
  granted_.buffer_count = request.count;
  for (std::uint32_t i = 0; i < request.count; ++i) {
    v4l2_buffer buffer{};
    buffer.type = kCapture;
    buffer.memory = V4L2_MEMORY_MMAP;
    buffer.index = i;
    if (xioctl(*device_, fd_, VIDIOC_QUERYBUF, &buffer) != 0)
      throw Error(path + ": VIDIOC_QUERYBUF " + std::to_string(i) + " failed: " + errno_text(errno));
    void* address = device_->mmap(buffer.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, buffer.m.offset);
    if (address == MAP_FAILED)
      throw Error(path + ": mmap of buffer " + std::to_string(i) + " failed: " + errno_text(errno));
    mappings_.push_back({address, buffer.length});
  }
  for (std::uint32_t i = 0; i < request.count; ++i)
    if (!queue_buffer(i)) throw Error(path + ": VIDIOC_QBUF failed: " + errno_text(errno));
  int type = kCapture;
  if (xioctl(*device_, fd_, VIDIOC_STREAMON, &type) != 0)
    throw Error(path + ": VIDIOC_STREAMON failed: " + errno_text(errno));
  last_kernel_sequence_.reset();
  last_progress_ = Clock::now();
  wait_for_frame_ = granted_.stall_timeout + options_.startup_grace;
}

bool V4l2Source::queue_buffer(std::uint32_t index) {
  v4l2_buffer buffer{};
  buffer.type = kCapture;
  buffer.memory = V4L2_MEMORY_MMAP;
  buffer.index = index;
  return xioctl(*device_, fd_, VIDIOC_QBUF, &buffer) == 0;
}

void V4l2Source::close_device() {
  if (fd_ < 0) return;
  // Best effort: on an unplugged device these fail with ENODEV, and close releases all.
  int type = kCapture;
  xioctl(*device_, fd_, VIDIOC_STREAMOFF, &type);
  for (const auto& m : mappings_) device_->munmap(m.address, m.length);
  mappings_.clear();
  v4l2_requestbuffers release{};
  release.type = kCapture;
  release.memory = V4L2_MEMORY_MMAP;
  xioctl(*device_, fd_, VIDIOC_REQBUFS, &release);
  device_->close(fd_);
  fd_ = -1;
}

bool V4l2Source::restart_stream() {
  ++stats_.stream_restarts;
  // STREAMOFF hands every buffer back to us, whatever state the driver left it in.
  int type = kCapture;
  if (xioctl(*device_, fd_, VIDIOC_STREAMOFF, &type) != 0) return false;
  for (std::uint32_t i = 0; i < mappings_.size(); ++i)
    if (!queue_buffer(i)) return false;
  if (xioctl(*device_, fd_, VIDIOC_STREAMON, &type) != 0) return false;
  last_kernel_sequence_.reset();
  last_progress_ = Clock::now();
  wait_for_frame_ = granted_.stall_timeout + options_.startup_grace;
  return true;
}

void V4l2Source::lose_device(const std::string& reason) {
  ++stats_.disconnects;
  spdlog::warn("{}: device lost ({}); reopening when it reappears", options_.path, reason);
  close_device();
  backoff_.reset();
  next_attempt_ = Clock::now() + backoff_.next();
}

void V4l2Source::on_stream_error(const std::string& what, int error) {
  if (error == ENODEV || error == ENXIO) {
    lose_device(what + ": " + errno_text(error));
    return;
  }
  ++stats_.io_errors;
  spdlog::warn("{}: {} failed ({}); restarting the stream", options_.path, what, errno_text(error));
  if (!restart_stream()) lose_device("restarting the stream after " + what + ": " + errno_text(errno));
}

void V4l2Source::on_stall() {
  ++stats_.timeouts;
  spdlog::warn("{}: no frame for {} ms; restarting the stream", options_.path, wait_for_frame_.count());
  if (!restart_stream()) lose_device("restarting the stream after a stall: " + errno_text(errno));
}

bool V4l2Source::reconnect_until(Clock::time_point deadline) {
  for (;;) {
    if (next_attempt_ > deadline) {
      std::this_thread::sleep_until(deadline);
      return false;
    }
    std::this_thread::sleep_until(next_attempt_);
    try {
      open_and_stream();
      ++stats_.reconnects;
      backoff_.reset();
      spdlog::info("{}: reopened, streaming {} {}x{}", options_.path, image::name(granted_.format),
                   granted_.width, granted_.height);
      return true;
    } catch (const Error& e) {
      spdlog::debug("{}: reopen failed: {}", options_.path, e.what());
      next_attempt_ = Clock::now() + backoff_.next();
    }
    if (Clock::now() >= deadline) return false;
  }
}

ReadStatus V4l2Source::read(image::Frame& out, milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    if (options_.max_frames != 0 && stats_.frames >= options_.max_frames) return ReadStatus::end_of_stream;
    if (fd_ < 0 && !reconnect_until(deadline)) return ReadStatus::timeout;
    // A stall is declared only when the driver has nothing at the stall deadline, so
    // time the caller spent between reads never counts against the camera.
    const auto stall_at = last_progress_ + wait_for_frame_;
    pollfd request{fd_, POLLIN, 0};
    const int ready = device_->poll(&request, 1, poll_ms(std::min(deadline, stall_at) - Clock::now()));
    if (ready < 0) {
      if (errno != EINTR) on_stream_error("poll", errno);
    } else if (ready == 0) {
      if (Clock::now() >= stall_at) on_stall();
    } else if (request.revents & (POLLHUP | POLLNVAL)) {
      lose_device("poll reported the device gone (POLLHUP)");
    } else if (request.revents & POLLERR) {
      on_stream_error("poll (POLLERR)", EIO);
    } else if (dequeue(out) == Dequeued::frame) {
      return ReadStatus::frame;
    }
    if (Clock::now() >= deadline) return ReadStatus::timeout;
  }
}

V4l2Source::Dequeued V4l2Source::dequeue(image::Frame& out) {
  v4l2_buffer buffer{};
  buffer.type = kCapture;
  buffer.memory = V4L2_MEMORY_MMAP;
  if (xioctl(*device_, fd_, VIDIOC_DQBUF, &buffer) != 0) {
    // EIO leaves the buffers in an unknown state: the stream restart re-queues them all.
    if (errno != EAGAIN) on_stream_error("VIDIOC_DQBUF", errno);
    return Dequeued::nothing;
  }
  last_progress_ = Clock::now();
  wait_for_frame_ = granted_.stall_timeout;
  if (buffer.index >= mappings_.size()) {
    on_stream_error("VIDIOC_DQBUF returned buffer index " + std::to_string(buffer.index), EIO);
    return Dequeued::nothing;
  }

  int requeue_error = 0;
  bool delivered = false;
  {
    const RequeueOnExit requeue([this](std::uint32_t i) { return queue_buffer(i); }, buffer.index,
                                requeue_error);
    if (last_kernel_sequence_ && buffer.sequence > *last_kernel_sequence_ + 1)
      stats_.sequence_gaps += buffer.sequence - *last_kernel_sequence_ - 1;
    if (!last_kernel_sequence_) sequence_base_ = next_sequence_ - buffer.sequence;  // mod 2^64
    last_kernel_sequence_ = buffer.sequence;
    const std::uint64_t sequence = sequence_base_ + buffer.sequence;
    next_sequence_ = sequence + 1;

    if (buffer.flags & V4L2_BUF_FLAG_ERROR) {
      ++stats_.error_buffers;
      ++stats_.corrupt;
    } else if (buffer.bytesused > mappings_[buffer.index].length ||
               !deliver(static_cast<const std::uint8_t*>(mappings_[buffer.index].address),
                        buffer.bytesused, out)) {
      ++stats_.corrupt;
    } else {
      const bool kernel_clock =
          (buffer.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
      out.info.timestamp_ns = kernel_clock ? static_cast<std::int64_t>(buffer.timestamp.tv_sec) * 1'000'000'000 +
                                                 static_cast<std::int64_t>(buffer.timestamp.tv_usec) * 1'000
                                           : monotonic_now_ns();
      out.info.sequence = sequence;
      ++stats_.frames;
      delivered = true;
    }
  }
  if (requeue_error != 0) on_stream_error("VIDIOC_QBUF", requeue_error);
  return delivered ? Dequeued::frame : Dequeued::dropped;
}

bool V4l2Source::deliver(const std::uint8_t* data, std::size_t size, image::Frame& out) {
  const std::span<const std::uint8_t> bytes(data, size);
  const auto format = granted_.format;
  const int width = granted_.width, height = granted_.height;
  if (format != image::PixelFormat::MJPEG) {
    const auto need = image::frame_bytes(format, width, height, granted_.stride);
    if (size < need) {
      spdlog::debug("{}: dropped a frame of {} bytes, {} needs {}", options_.path, size, image::name(format), need);
      return false;
    }
    out.assign(format, width, height, granted_.stride, bytes.first(need));
    return true;
  }
  const auto problem = options_.decode_mjpeg ? decode_mjpeg_frame(bytes, width, height, decoded_, out)
                                             : mjpeg_marker_problem(bytes);
  if (problem) {
    spdlog::debug("{}: dropped a corrupt frame: {}", options_.path, *problem);
    return false;
  }
  if (!options_.decode_mjpeg) out.assign(format, width, height, 0, bytes);
  return true;
}

}  // namespace divcam::capture
