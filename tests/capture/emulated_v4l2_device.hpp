// An in-process V4L2 capture device for the tests: it answers the calls of the seam
// (V4l2Device) the way the kernel's documentation says a single-planar mmap capture
// driver does (format negotiation that adjusts instead of failing, REQBUFS/QUERYBUF/
// QBUF/DQBUF with EAGAIN on O_NONBLOCK, STREAMON/STREAMOFF returning every buffer,
// POLLERR when nothing can arrive, ENODEV after unplug), plays generated frames, and
// injects faults at given frame numbers.
//
// It lives with the tests, not in the library: it is a fake kernel, and nothing in a
// production binary should be able to pick it up instead of a real device (the demo
// and the daemon's dry runs use the synthetic camera, which needs no V4L2 at all).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "v4l2/v4l2_device.hpp"
#include "divcam/image/pixel_format.hpp"

namespace divcam::capture::testing {

struct EmulatedFormat {
  image::PixelFormat format;
  std::vector<cv::Size> sizes;  // discrete frame sizes
  std::vector<int> rates;       // discrete frame rates (fps), the same for every size
};

struct EmulatedMenuItem {
  std::int64_t index;
  std::string name;
};

struct EmulatedControl {
  std::uint32_t id;
  std::string name;
  std::uint32_t type;  // V4L2_CTRL_TYPE_*
  std::int64_t minimum, maximum, step, default_value;
  std::uint32_t flags = 0;
  std::vector<EmulatedMenuItem> menu;  // valid entries of a menu control (may have holes)
};

enum class Fault {
  unplug,          // the node disappears for `duration`: ENODEV, POLLERR|POLLHUP, open fails
  dqbuf_eio,       // one DQBUF fails with EIO, and the driver keeps that buffer (the worst case)
  queue_error,     // an unrecoverable stream error (vb2_queue_error): POLLERR, EIO until STREAMOFF
  stall,           // no frame for `duration`
  drop,            // `count` frames are lost before this one (a sequence gap)
  error_flag,      // the frame is returned with V4L2_BUF_FLAG_ERROR
  corrupt_mjpeg,   // SOI and EOI intact, garbage between: only decoding can tell
  truncate,        // bytesused cut to half (an MJPEG frame loses its EOI)
};

struct FaultEvent {
  std::uint64_t at_frame;  // the device's frame counter (counts every frame it produces)
  Fault fault;
  std::chrono::milliseconds duration{0};
  std::uint32_t count = 1;
};

struct EmulatedConfig {
  std::string path = "/dev/video0";
  std::vector<std::string> aliases;  // more names of the node, e.g. its /dev/v4l/by-id link
  std::string card = "Emulated Camera";
  std::vector<EmulatedFormat> formats;  // empty: all seven divcam formats at 32x24 and 64x48
  std::vector<EmulatedControl> controls;  // empty: brightness, gain, auto exposure, exposure, white balance
  std::uint32_t extra_fourcc = 0;       // also list a format divcam does not handle (0: none)
  std::size_t stride_alignment = 1;     // bytesperline rounded up (not for YUV420)
  unsigned min_buffers = 2;
  unsigned max_buffers = 32;
  bool capture_capable = true;          // false: a metadata node (no V4L2_CAP_VIDEO_CAPTURE)
};

class EmulatedV4l2Device final : public V4l2Device {
 public:
  explicit EmulatedV4l2Device(EmulatedConfig config = {});
  ~EmulatedV4l2Device() override;

  int open(const std::string& path, int flags) override;
  int close(int fd) override;
  int ioctl(int fd, unsigned long request, void* arg) override;
  void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) override;
  int munmap(void* address, std::size_t length) override;
  int poll(pollfd* fds, nfds_t count, int timeout_ms) override;

  void schedule(FaultEvent event);
  void unplug(std::chrono::milliseconds duration);  // right now

  // What the test checks against.
  struct Produced {
    std::uint32_t sequence;  // the kernel sequence number of the frame
    cv::Mat bgr;             // the picture it was rendered from
  };
  // The frame with this kernel timestamp (each frame has a distinct one), or nullptr.
  const Produced* produced(std::int64_t timestamp_ns) const;
  std::uint64_t frames_produced() const { return produced_count_; }
  std::chrono::steady_clock::time_point last_replug() const { return last_replug_; }
  std::size_t open_handles() const { return handles_.size(); }
  std::size_t live_mappings() const { return mappings_.size(); }
  // Buffers of the present device: allocated, and queued in the driver (incoming + done).
  std::size_t buffers_allocated() const;
  std::size_t buffers_in_driver() const;
  std::int64_t control_value(std::uint32_t id) const;

 private:
  struct Instance;
  struct Handle {
    std::shared_ptr<Instance> instance;
    bool nonblocking;
  };
  struct Mapping {
    std::shared_ptr<Instance> instance;
    std::uint32_t index;
  };

  Instance* present();  // the plugged-in device, created on demand after a replug
  Handle* handle(int fd);
  int dispatch(Handle& h, unsigned long request, void* arg);
  int dequeue(Handle& h, void* arg);
  bool produce(Instance& device);  // fills the oldest queued buffer, applying faults
  void render(Instance& device);   // the frames of the current format
  void fill(Instance& device, std::uint32_t index);
  bool unplugged_now() const;

  EmulatedConfig config_;
  std::shared_ptr<Instance> current_;
  std::map<int, Handle> handles_;
  std::multimap<void*, Mapping> mappings_;
  std::multimap<std::uint64_t, FaultEvent> faults_;
  int next_fd_ = 100;
  std::uint64_t produced_count_ = 0;
  std::int64_t clock_base_ns_ = 0;
  std::chrono::steady_clock::time_point absent_until_{};
  std::chrono::steady_clock::time_point last_replug_{};
  std::chrono::steady_clock::time_point stalled_until_{};
  std::uint32_t pending_drops_ = 0;
  std::map<std::int64_t, Produced> log_;
};

// A test pattern whose every frame differs: a diagonal texture over a level that steps
// with the frame number, so a mixed-up buffer or a wrong stride shows in the pixels.
cv::Mat test_pattern(cv::Size size, std::uint64_t frame);

}  // namespace divcam::capture::testing
