// The seam between the V4L2 backend and the kernel: the six calls a V4L2 capture
// application makes (open, close, ioctl, mmap, munmap, poll), with the kernel's
// conventions (return -1 and set errno on failure; MAP_FAILED from mmap). Production uses
// SystemV4l2Device; the tests plug in an emulated capture device with fault injection.
#pragma once

#include <poll.h>
#include <sys/types.h>

#include <cstddef>
#include <memory>
#include <string>

namespace divcam::capture {

class V4l2Device {
 public:
  virtual ~V4l2Device() = default;

  virtual int open(const std::string& path, int flags) = 0;
  virtual int close(int fd) = 0;
  virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
  virtual void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) = 0;
  virtual int munmap(void* address, std::size_t length) = 0;
  virtual int poll(pollfd* fds, nfds_t count, int timeout_ms) = 0;
};

// The real device nodes, through libv4l2 (v4l2_open, v4l2_ioctl, v4l2_mmap, ...): the
// same calls as the syscalls for formats the camera produces natively, and libv4l's
// conversion for the ones it does not (a camera that only streams Bayer or a vendor
// format still offers BGR24/YUV420), plus its per-device quirk handling. poll() is the
// plain syscall: libv4l2 has no wrapper because the fd is the kernel's.
class SystemV4l2Device final : public V4l2Device {
 public:
  int open(const std::string& path, int flags) override;
  int close(int fd) override;
  int ioctl(int fd, unsigned long request, void* arg) override;
  void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) override;
  int munmap(void* address, std::size_t length) override;
  int poll(pollfd* fds, nfds_t count, int timeout_ms) override;
};

std::shared_ptr<V4l2Device> system_v4l2_device();

// ioctl retried on EINTR, as every V4L2 application must.
int xioctl(V4l2Device& device, int fd, unsigned long request, void* arg);

}  // namespace divcam::capture
