#include "v4l2/v4l2_device.hpp"

#include <libv4l2.h>

#include <cerrno>

namespace divcam::capture {

int SystemV4l2Device::open(const std::string& path, int flags) {
  return v4l2_open(path.c_str(), flags);
}

int SystemV4l2Device::close(int fd) { return v4l2_close(fd); }

int SystemV4l2Device::ioctl(int fd, unsigned long request, void* arg) {
  return v4l2_ioctl(fd, request, arg);
}

void* SystemV4l2Device::mmap(std::size_t length, int prot, int flags, int fd, off_t offset) {
  return v4l2_mmap(nullptr, length, prot, flags, fd, offset);
}

int SystemV4l2Device::munmap(void* address, std::size_t length) {
  return v4l2_munmap(address, length);
}

int SystemV4l2Device::poll(pollfd* fds, nfds_t count, int timeout_ms) {
  return ::poll(fds, count, timeout_ms);
}

std::shared_ptr<V4l2Device> system_v4l2_device() {
  static const auto device = std::make_shared<SystemV4l2Device>();
  return device;
}

int xioctl(V4l2Device& device, int fd, unsigned long request, void* arg) {
  int result = 0;
  do {
    result = device.ioctl(fd, request, arg);
  } while (result == -1 && errno == EINTR);
  return result;
}

}  // namespace divcam::capture
