// Live capture from a V4L2 device with mmap streaming, built to run unattended: every
// dequeued buffer goes back to the driver on every path, a stalled stream is restarted,
// and an unplugged camera is reopened (with backoff) when its node reappears.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "divcam/capture/v4l2_options.hpp"
#include "v4l2/v4l2_device.hpp"

namespace divcam::capture {

// What the driver granted (VIDIOC_G_FMT, G_PARM, REQBUFS after negotiation).
struct V4l2Granted {
  std::string driver, card, bus_info;
  image::PixelFormat format = image::PixelFormat::GREY;  // as captured (before MJPEG decoding)
  int width = 0, height = 0;
  std::size_t stride = 0;      // bytesperline
  std::size_t image_size = 0;  // sizeimage
  double fps = 0.0;            // 0 when the driver does not report it
  unsigned buffer_count = 0;
  std::chrono::microseconds exposure{0};  // exposure_time_absolute when the driver has it
  std::chrono::milliseconds stall_timeout{0};
};

// SourceStats plus what the V4L2 backend does about faults.
struct V4l2Stats : SourceStats {
  std::uint64_t error_buffers = 0;    // dequeued with V4L2_BUF_FLAG_ERROR (in `corrupt`)
  std::uint64_t io_errors = 0;        // EIO (or other stream errors) from DQBUF/QBUF/poll
  std::uint64_t stream_restarts = 0;  // STREAMOFF, re-queue all, STREAMON
  std::uint64_t disconnects = 0;      // device lost (ENODEV, failed restart)
};

// Delays between reopen attempts: `initial`, doubling, never above `max`, so a device
// that reappears is found within `max` of its return however long it was away.
class ReconnectBackoff {
 public:
  ReconnectBackoff(std::chrono::milliseconds initial, std::chrono::milliseconds max);
  std::chrono::milliseconds next();
  void reset() { next_ = initial_; }

 private:
  std::chrono::milliseconds initial_, max_, next_;
};

class V4l2Source final : public FrameSource {
 public:
  // Opens the device and starts streaming; throws divcam::Error when that fails (a
  // missing device, no capture capability, a format divcam cannot handle, bad controls).
  V4l2Source(V4l2Options options, std::shared_ptr<V4l2Device> device = system_v4l2_device());
  ~V4l2Source() override;
  V4l2Source(const V4l2Source&) = delete;
  V4l2Source& operator=(const V4l2Source&) = delete;

  SourceInfo info() const override;
  ReadStatus read(image::Frame& out, std::chrono::milliseconds timeout) override;
  SourceStats stats() const override { return stats_; }

  const V4l2Stats& v4l2_stats() const { return stats_; }
  const V4l2Granted& granted() const { return granted_; }
  bool streaming() const { return fd_ >= 0; }

 private:
  using Clock = std::chrono::steady_clock;
  struct Mapping {
    void* address = nullptr;
    std::size_t length = 0;
  };
  enum class Dequeued { frame, dropped, nothing };

  void open_and_stream();
  void negotiate();
  void check_capabilities();
  void negotiate_format();
  void negotiate_rate();
  void derive_stall_timeout();
  void start_buffers();
  void close_device();
  bool restart_stream();
  void lose_device(const std::string& reason);
  void on_stream_error(const std::string& what, int error);
  void on_stall();
  bool reconnect_until(Clock::time_point deadline);
  Dequeued dequeue(image::Frame& out);
  bool deliver(const std::uint8_t* data, std::size_t size, image::Frame& out);
  bool queue_buffer(std::uint32_t index);

  V4l2Options options_;
  std::shared_ptr<V4l2Device> device_;
  int fd_ = -1;
  std::vector<Mapping> mappings_;
  V4l2Granted granted_;
  V4l2Stats stats_;
  Clock::time_point last_progress_{};
  std::chrono::milliseconds wait_for_frame_{0};  // the current stall threshold
  Clock::time_point next_attempt_{};
  ReconnectBackoff backoff_;
  std::optional<std::uint32_t> last_kernel_sequence_;
  std::uint64_t sequence_base_ = 0;   // makes delivered sequences continue across restarts
  std::uint64_t next_sequence_ = 0;
  cv::Mat decoded_;
};

}  // namespace divcam::capture
