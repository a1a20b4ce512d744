#include "segment.hpp"

#include <cerrno>
#include <climits>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <linux/futex.h>
#include <sys/mman.h>
#include <sys/statvfs.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "divcam/core/error.hpp"
#include "divcam/image/pixel_format.hpp"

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
  l.slot_count = slot_count;
  l.pixel_capacity = pixel_capacity;
  l.slot_size = (DIVCAM_SHM_SLOT_HEADER_SIZE + pixel_capacity + a - 1) / a * a;
  l.slots_offset = DIVCAM_SHM_HEADER_SIZE;
  l.segment_size = l.slots_offset + slot_count * l.slot_size;
  return l;
}

std::string check_header(const divcam_shm_header& h, std::uint64_t object_size) {
  if (object_size < sizeof(divcam_shm_header) || h.magic == 0) return std::string(kNotReady);
  if (h.magic != DIVCAM_SHM_MAGIC) return "it is not a divcam segment (wrong magic)";
  if (h.abi_version != DIVCAM_SHM_ABI_VERSION)
    return "its producer writes ABI version " + std::to_string(h.abi_version) +
           ", this reader reads version " + std::to_string(DIVCAM_SHM_ABI_VERSION) +
           (h.abi_version < DIVCAM_SHM_ABI_VERSION ? " (update the producer, divcamd)"
                                                   : " (update the consumer, libdivcam-shm)");
  if (h.header_size != DIVCAM_SHM_HEADER_SIZE || h.slot_header_size != DIVCAM_SHM_SLOT_HEADER_SIZE)
    return "its header or slot header size differs from ABI version " +
           std::to_string(DIVCAM_SHM_ABI_VERSION);
  if (h.slot_count < kMinSlots || h.slot_count > kMaxSlots)
    return "it has " + std::to_string(h.slot_count) + " slots, allowed " +
           std::to_string(kMinSlots) + " to " + std::to_string(kMaxSlots);
  if (h.slots_offset != DIVCAM_SHM_HEADER_SIZE)
    return "its slots start at " + std::to_string(h.slots_offset) + ", not at " +
           std::to_string(DIVCAM_SHM_HEADER_SIZE);
  // Bounding the capacity by the object's size (below 2^63) keeps layout() from wrapping.
  if (h.pixel_capacity > object_size)
    return "its pixel capacity of " + std::to_string(h.pixel_capacity) +
           " bytes exceeds the object's " + std::to_string(object_size);
  std::uint64_t slots_bytes = 0, segment_size = 0;
  if (h.slot_size != layout(h.slot_count, h.pixel_capacity).slot_size ||
      __builtin_mul_overflow(std::uint64_t{h.slot_count}, h.slot_size, &slots_bytes) ||
      __builtin_add_overflow(h.slots_offset, slots_bytes, &segment_size) ||
      h.segment_size != segment_size)
    return "its slot layout is inconsistent with slot_count and pixel_capacity";
  if (h.segment_size != object_size)
    return "its header says " + std::to_string(h.segment_size) + " bytes but the object has " +
           std::to_string(object_size);
  // A format this reader does not know is no error (view() says so); a known one must fit.
  if (const auto format = image::from_fourcc(h.fourcc); format && !image::is_compressed(*format)) {
    if (h.width < 1 || h.height < 1 || h.width > 65535 || h.height > 65535)
      return "its frame size " + std::to_string(h.width) + "x" + std::to_string(h.height) +
             " is outside 1x1 to 65535x65535";
    const int width = static_cast<int>(h.width), height = static_cast<int>(h.height);
    if (h.stride < image::min_stride(*format, width))
      return "its stride " + std::to_string(h.stride) + " is less than a row of " +
             std::to_string(h.width) + " pixels";
    if (image::frame_bytes(*format, width, height, h.stride) > h.pixel_capacity)
      return "its " + std::to_string(h.width) + "x" + std::to_string(h.height) +
             " frames do not fit into its pixel capacity of " + std::to_string(h.pixel_capacity) +
             " bytes";
  }
  return {};
}

Layout layout_of(const divcam_shm_header& h) {
  return {h.slot_count, h.pixel_capacity, h.slot_size, h.slots_offset, h.segment_size};
}

divcam_shm_header snapshot(const divcam_shm_header& shared) {
  // Only the part that is constant once the magic is there; the words after it change
  // with every commit and are read atomically where needed.
  constexpr std::size_t constant_end = offsetof(divcam_shm_header, wake_futex);
  divcam_shm_header copy{};
  copy.magic = load(shared.magic);
  std::memcpy(reinterpret_cast<std::uint8_t*>(&copy) + sizeof copy.magic,
              reinterpret_cast<const std::uint8_t*>(&shared) + sizeof copy.magic,
              constant_end - sizeof copy.magic);
  return copy;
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

namespace {
std::string bytes_text(std::uint64_t bytes) {
  char mib[32];
  std::snprintf(mib, sizeof mib, "%.1f", static_cast<double>(bytes) / (1 << 20));
  return std::to_string(bytes) + " bytes (" + mib + " MiB)";
}
}  // namespace

void reserve(int fd, std::uint64_t size) {
  const int error = posix_fallocate(fd, 0, static_cast<off_t>(size));  // returns, not errno
  if (error == 0) return;
  struct statvfs fs{};
  if (error == ENOSPC && fstatvfs(fd, &fs) == 0)
    throw Error("needs " + bytes_text(size) + " but its file system has " +
                bytes_text(std::uint64_t{fs.f_bavail} * fs.f_frsize) +
                " free; enlarge /dev/shm (e.g. docker --shm-size) or use fewer or smaller slots");
  throw Error("cannot reserve " + bytes_text(size) + ": " + errno_text(error));
}

std::string check_owner(uid_t owner, mode_t mode, std::optional<uid_t> also_trusted) {
  const uid_t self = geteuid();
  if (owner != self && owner != 0 && owner != also_trusted)
    return "it is owned by uid " + std::to_string(owner) + ", not by this user (uid " +
           std::to_string(self) + "), root" +
           (also_trusted ? " or the producer uid " + std::to_string(*also_trusted)
                         : std::string(" or a configured producer uid"));
  if ((mode & 0022) != 0) return "others than its owner may write it (mode " + mode_text(mode) + ")";
  return {};
}

std::string mode_text(mode_t mode) {
  char text[8];
  std::snprintf(text, sizeof text, "%04o", static_cast<unsigned>(mode & 07777));
  return text;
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
