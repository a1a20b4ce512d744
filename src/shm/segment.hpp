// What the producer and the consumers share besides the ABI: object names, the layout
// arithmetic, header validation, atomic access to the shared words, the futex and the
// producer lock. Private to src/shm.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <sys/types.h>

#include "divcam/shm_abi.h"

namespace divcam::shm::detail {

// "/NAME" for shm_open from "NAME" (or "/NAME"); throws divcam::Error for an empty name,
// a '/' inside it, "." or "..", or more than 200 characters.
std::string object_name(std::string_view name);

inline constexpr std::uint32_t kMinSlots = 2;  // one slot would always be the one being written
inline constexpr std::uint32_t kMaxSlots = 1024;

// Where everything of a segment is. The producer computes it, the consumers take it from
// a validated header, and both keep it in private memory: nobody reads it back from the
// shared mapping, whose bytes another process could change.
struct Layout {
  std::uint32_t slot_count = 0;
  std::uint64_t pixel_capacity = 0;
  std::uint64_t slot_size = 0;     // header + pixels, rounded up to DIVCAM_SHM_SLOT_ALIGN
  std::uint64_t slots_offset = 0;  // DIVCAM_SHM_HEADER_SIZE
  std::uint64_t segment_size = 0;
};
// For slot_count <= kMaxSlots and pixel_capacity below 2^62 (no overflow).
Layout layout(std::uint32_t slot_count, std::uint64_t pixel_capacity);

// Checks a private copy of a segment's header against this ABI and the object's real
// size (fstat) with overflow-checked arithmetic. Returns an empty string when every slot
// it describes lies inside the object, otherwise what is wrong. A segment still being
// created (smaller than a header, magic not yet written) reports "not ready".
std::string check_header(const divcam_shm_header& header, std::uint64_t object_size);
inline constexpr std::string_view kNotReady = "not ready";
// The layout of a header check_header accepted.
Layout layout_of(const divcam_shm_header& header);

// The header's bytes copied out of the mapping, magic first (acquire): a copy that has the
// magic has everything the producer wrote before it.
divcam_shm_header snapshot(const divcam_shm_header& shared);

// Shared words are accessed atomically: the other side is another process.
template <typename T>
T load(const T& word, std::memory_order order = std::memory_order_acquire) {
  static_assert(std::atomic_ref<T>::is_always_lock_free);
  return std::atomic_ref<T>(const_cast<T&>(word)).load(order);
}
template <typename T>
void store(T& word, T value, std::memory_order order = std::memory_order_release) {
  std::atomic_ref<T>(word).store(value, order);
}

inline const divcam_shm_slot& slot_at(const void* base, const Layout& l, std::uint64_t sequence) {
  const std::uint64_t index = (sequence - 1) % l.slot_count;
  return *reinterpret_cast<const divcam_shm_slot*>(static_cast<const std::uint8_t*>(base) +
                                                   l.slots_offset + index * l.slot_size);
}

std::int64_t monotonic_ns();
std::int64_t realtime_ns();

// Wakes every process waiting on `word` (shared futex: any mapping of the segment).
void futex_wake_all(std::uint32_t& word);
// Sleeps while *word == expected, at most `timeout` (negative: no limit). Returns false on
// timeout; true when woken, interrupted, or when *word already differed.
bool futex_wait(const std::uint32_t& word, std::uint32_t expected, std::chrono::nanoseconds timeout);

// The producer holds an open-file-description write lock on its segment for its
// lifetime; the kernel drops it when the producer dies, however it dies.
bool try_lock_producer(int fd);              // false: another producer holds it
bool producer_lock_held(int fd);             // works on a read-only descriptor

// Allocates all `size` bytes of the object now (posix_fallocate), so that a full file
// system is an error here instead of a SIGBUS on first touch; the error names the bytes
// needed and the bytes free.
void reserve(int fd, std::uint64_t size);

// Whether a segment's owner and mode can be trusted: owned by this process's effective
// user, root or `also_trusted`, and writable by its owner only. Empty if so, otherwise why not.
std::string check_owner(uid_t owner, mode_t mode, std::optional<uid_t> also_trusted);
// The permission bits of a mode as "0640".
std::string mode_text(mode_t mode);

// RAII file descriptor and mapping.
class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  Fd(Fd&& o) noexcept : fd_(o.release()) {}
  Fd& operator=(Fd&& o) noexcept;
  ~Fd();
  int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }
  explicit operator bool() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

class Mapping {
 public:
  Mapping() = default;
  // mmap(MAP_SHARED) of the whole object; PROT_READ, plus PROT_WRITE when `writable`.
  Mapping(int fd, std::uint64_t size, bool writable);
  Mapping(Mapping&& o) noexcept;
  Mapping& operator=(Mapping&& o) noexcept;
  ~Mapping();
  void* data() const { return data_; }
  std::uint64_t size() const { return size_; }
  explicit operator bool() const { return data_ != nullptr; }

 private:
  void* data_ = nullptr;
  std::uint64_t size_ = 0;
};

std::string errno_text(int error);

}  // namespace divcam::shm::detail
