#include "segment.hpp"

#include <cerrno>
#include <climits>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <linux/futex.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "divcam/core/error.hpp"

namespace divcam::shm::detail {

std::string object_name(std::string_view name) {
  if (!name.empty() && name.front() == '/') name.remove_prefix(1);
  if (name.empty() || name.size() > 200 || name.find('/') != std::string_view::npos ||
      name.find('\0') != std::string_view::npos || name == "." || name == "..")
    throw Error("shared-memory name \"" + std::string(name) +
                "\" is invalid: allowed are 1 to 200 characters without '/' (not \".\" or \"..\")");
  std::string object(1, '/');
  object.append(name);
  return object;
}

Layout layout(std::uint32_t slot_count, std::uint64_t pixel_capacity) {
  Layout l;
  const std::uint64_t a = DIVCAM_SHM_SLOT_ALIGN;
  l.slot_size = (DIVCAM_SHM_SLOT_HEADER_SIZE + pixel_capacity + a - 1) / a * a;
  l.slots_offset = DIVCAM_SHM_HEADER_SIZE;
  l.segment_size = l.slots_offset + slot_count * l.slot_size;
  return l;
}

std::string check_header(const divcam_shm_header& h, std::uint64_t object_size) {
  if (object_size < sizeof(divcam_shm_header)) return std::string(kNotReady);
  const std::uint64_t magic = load(h.magic);  // written last (release) by the producer
  if (magic == 0) return std::string(kNotReady);
  if (magic != DIVCAM_SHM_MAGIC) return "it is not a divcam segment (wrong magic)";
  if (h.abi_version != DIVCAM_SHM_ABI_VERSION)
    return "its ABI version is " + std::to_string(h.abi_version) + ", this reader knows " +
           std::to_string(DIVCAM_SHM_ABI_VERSION);
  if (h.header_size != DIVCAM_SHM_HEADER_SIZE || h.slot_header_size != DIVCAM_SHM_SLOT_HEADER_SIZE)
    return "its header or slot header size differs from ABI version 1";
  if (h.slot_count == 0) return "it has no slots";
  const Layout expected = layout(h.slot_count, h.pixel_capacity);
  if (h.slot_size != expected.slot_size || h.slots_offset != expected.slots_offset ||
      h.segment_size != expected.segment_size)
    return "its slot layout is inconsistent with slot_count and pixel_capacity";
  if (h.segment_size != object_size)
    return "its header says " + std::to_string(h.segment_size) + " bytes but the object has " +
           std::to_string(object_size);
  return {};
}

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void futex_wake_all(std::uint32_t& word) {
  // Not FUTEX_PRIVATE_FLAG: the waiters are other processes with their own mappings.
  syscall(SYS_futex, &word, FUTEX_WAKE, INT_MAX, nullptr, nullptr, 0);
}

bool futex_wait(const std::uint32_t& word, std::uint32_t expected, std::chrono::nanoseconds timeout) {
  timespec ts{};
  const timespec* limit = nullptr;
  if (timeout.count() >= 0) {
    ts.tv_sec = static_cast<time_t>(timeout.count() / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(timeout.count() % 1'000'000'000);
    limit = &ts;
  }
  // FUTEX_WAIT only reads the word, so it works on a PROT_READ mapping.
  const long r = syscall(SYS_futex, &word, FUTEX_WAIT, expected, limit, nullptr, 0);
  return !(r == -1 && errno == ETIMEDOUT);
}

namespace {
flock whole_file(short type) {
  flock l{};
  l.l_type = type;
  l.l_whence = SEEK_SET;
  l.l_start = 0;
  l.l_len = 0;
  return l;
}
}  // namespace

bool try_lock_producer(int fd) {
  flock l = whole_file(F_WRLCK);
  if (fcntl(fd, F_OFD_SETLK, &l) == 0) return true;
  if (errno == EAGAIN || errno == EACCES) return false;
  throw Error("cannot lock the shared-memory segment: " + errno_text(errno));
}

bool producer_lock_held(int fd) {
  flock l = whole_file(F_RDLCK);
  if (fcntl(fd, F_OFD_GETLK, &l) != 0)
    throw Error("cannot query the shared-memory segment's lock: " + errno_text(errno));
  return l.l_type != F_UNLCK;
}

Fd& Fd::operator=(Fd&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) close(fd_);
    fd_ = o.release();
  }
  return *this;
}

Fd::~Fd() {
  if (fd_ >= 0) close(fd_);
}

Mapping::Mapping(int fd, std::uint64_t size, bool writable) : size_(size) {
  void* p = mmap(nullptr, size, writable ? PROT_READ | PROT_WRITE : PROT_READ, MAP_SHARED, fd, 0);
  if (p == MAP_FAILED)
    throw Error("cannot map the shared-memory segment (" + std::to_string(size) +
                " bytes): " + errno_text(errno));
  data_ = p;
}

Mapping::Mapping(Mapping&& o) noexcept
    : data_(std::exchange(o.data_, nullptr)), size_(std::exchange(o.size_, 0)) {}

Mapping& Mapping::operator=(Mapping&& o) noexcept {
  if (this != &o) {
    if (data_) munmap(data_, size_);
    data_ = std::exchange(o.data_, nullptr);
    size_ = std::exchange(o.size_, 0);
  }
  return *this;
}

Mapping::~Mapping() {
  if (data_) munmap(data_, size_);
}

std::string errno_text(int error) { return std::strerror(error); }

}  // namespace divcam::shm::detail
