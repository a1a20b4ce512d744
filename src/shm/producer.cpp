#include "divcam/shm/producer.hpp"

#include <fcntl.h>
#include <grp.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <optional>
#include <vector>

#include "divcam/core/error.hpp"
#include "segment.hpp"

namespace divcam::shm {

using detail::Fd;
using detail::Mapping;

namespace {

using detail::kMaxSlots;
using detail::kMinSlots;
constexpr std::uint64_t kMaxSegmentBytes = std::uint64_t{64} << 30;

struct Geometry {
  std::size_t stride = 0;
  std::uint64_t pixel_capacity = 0;
  std::uint64_t full_frame_bytes = 0;  // 0 for compressed formats
  detail::Layout layout;
};

Geometry check_config(const ProducerConfig& c) {
  if (c.slots < kMinSlots || c.slots > kMaxSlots)
    throw Error("shared memory: slots = " + std::to_string(c.slots) + ", allowed " +
                std::to_string(kMinSlots) + " to " + std::to_string(kMaxSlots));
  if (c.width < 1 || c.height < 1 || c.width > 65535 || c.height > 65535)
    throw Error("shared memory: frame size " + std::to_string(c.width) + "x" +
                std::to_string(c.height) + ", allowed 1x1 to 65535x65535");
  // Consumers only read (PROT_READ); anyone else who could write could forge frames.
  if ((c.mode & ~mode_t{0777}) != 0 || (c.mode & 0600) != 0600 || (c.mode & 0022) != 0) {
    char text[16];
    std::snprintf(text, sizeof text, "%04o", static_cast<unsigned>(c.mode));
    throw Error(std::string("shared memory: mode ") + text +
                " is not allowed: permission bits only, owner read+write, and no write access "
                "for group or others (consumers only need read access, e.g. 0640)");
  }
  Geometry g;
  const std::size_t minimum = image::min_stride(c.format, c.width);
  g.stride = c.stride == 0 ? minimum : c.stride;
  if (g.stride < minimum || g.stride > 0xFFFFFFFFu)
    throw Error("shared memory: stride " + std::to_string(g.stride) + " for " +
                std::string(image::name(c.format)) + " " + std::to_string(c.width) +
                " pixels wide, allowed " + std::to_string(minimum) + " to 4294967295");
  if (image::is_compressed(c.format)) {
    if (c.pixel_capacity == 0)
      throw Error("shared memory: a compressed format (" + std::string(image::name(c.format)) +
                  ") needs pixel_capacity, the largest frame in bytes");
    g.pixel_capacity = c.pixel_capacity;
  } else {
    g.full_frame_bytes = image::frame_bytes(c.format, c.width, c.height, g.stride);
    if (c.pixel_capacity != 0 && c.pixel_capacity < g.full_frame_bytes)
      throw Error("shared memory: pixel_capacity " + std::to_string(c.pixel_capacity) +
                  " is less than one frame (" + std::to_string(g.full_frame_bytes) + " bytes)");
    g.pixel_capacity = std::max<std::uint64_t>(c.pixel_capacity, g.full_frame_bytes);
  }
  g.layout = detail::layout(c.slots, g.pixel_capacity);
  if (g.layout.segment_size > kMaxSegmentBytes)
    throw Error("shared memory: " + std::to_string(c.slots) + " slots of " +
                std::to_string(g.layout.slot_size) + " bytes exceed the 64 GiB limit");
  return g;
}

std::optional<gid_t> group_id(const std::string& group) {
  if (group.empty()) return std::nullopt;
  std::vector<char> buffer(16384);
  for (;;) {
    ::group entry{};
    ::group* found = nullptr;
    const int r = getgrnam_r(group.c_str(), &entry, buffer.data(), buffer.size(), &found);
    if (r == ERANGE && buffer.size() < (1u << 20)) {
      buffer.resize(buffer.size() * 4);
      continue;
    }
    if (r != 0 || found == nullptr)
      throw Error("shared memory: group \"" + group + "\" does not exist");
    return found->gr_gid;
  }
}

// A segment left behind by a producer that is gone: unlinked at once, woken (as
// REPLACED) only after its successor is live so its consumers find the new one.
struct Predecessor {
  Fd fd;
  Mapping mapping;  // its header only
  std::uint64_t epoch = 0;

  divcam_shm_header* header() const { return static_cast<divcam_shm_header*>(mapping.data()); }
};

// The object in the way of a new segment `object`: replaced only if it is verifiably a
// divcam segment (magic and ABI version) of this user, writable by nobody else, whose
// producer is gone. nullopt if it vanished meanwhile; anything else is refused, naming it.
std::optional<Predecessor> take_over(const std::string& object) {
  const std::string remove_it = "; remove it (rm /dev/shm" + object + ") or choose another name";
  Fd fd(shm_open(object.c_str(), O_RDWR, 0));
  if (!fd) {
    const int error = errno;
    if (error == ENOENT) return std::nullopt;  // gone meanwhile: create again
    struct stat st{};
    const std::string who = stat(("/dev/shm" + object).c_str(), &st) == 0
                                ? " (owner uid " + std::to_string(st.st_uid) + ", mode " +
                                      detail::mode_text(st.st_mode) + ")"
                                : std::string();
    throw Error("shared memory " + object + " exists" + who + " but cannot be opened: " +
                detail::errno_text(error) + remove_it);
  }
  struct stat st{};
  if (fstat(fd.get(), &st) != 0)
    throw Error("shared memory " + object + ": fstat: " + detail::errno_text(errno));
  auto refuse = [&](const std::string& what) {
    throw Error("shared memory " + object + " exists and " + what + remove_it);
  };
  if (st.st_uid != geteuid())
    refuse("belongs to uid " + std::to_string(st.st_uid) + ", not to this producer's uid " +
           std::to_string(geteuid()));
  if ((st.st_mode & 0022) != 0)
    refuse("is writable by group or others (mode " + detail::mode_text(st.st_mode) +
           "), so it is no segment divcam made");
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size < sizeof(divcam_shm_header))
    refuse("is not a divcam segment (" + std::to_string(size) + " bytes, less than a header)");
  Predecessor p;
  p.mapping = Mapping(fd.get(), sizeof(divcam_shm_header), true);
  const divcam_shm_header old = detail::snapshot(*p.header());
  if (old.magic != DIVCAM_SHM_MAGIC)
    refuse(old.magic == 0 ? "is not a divcam segment (no magic: empty, zero-filled or never finished)"
                          : "is not a divcam segment (wrong magic)");
  if (old.abi_version != DIVCAM_SHM_ABI_VERSION)
    refuse("is a divcam segment of ABI version " + std::to_string(old.abi_version) +
           ", not " + std::to_string(DIVCAM_SHM_ABI_VERSION));
  if (!detail::try_lock_producer(fd.get()))
    throw Error("shared memory " + object + " is in use by a running producer (pid " +
                std::to_string(old.producer_pid) + "); stop it or choose another name");
  if (shm_unlink(object.c_str()) != 0 && errno != ENOENT)
    throw Error("shared memory " + object + ": cannot remove the segment of the exited producer: " +
                detail::errno_text(errno));
  p.epoch = old.epoch;
  p.fd = std::move(fd);
  return p;
}

}  // namespace

// The layout, the head and every slot's seqlock live here and are only written out:
// whatever another process writes into the mapping never steers the producer's writes.
struct Producer::State {
  std::string name;
  Fd fd;
  Mapping mapping;
  Geometry geometry;
  ProducerConfig config;
  std::uint64_t epoch = 0;
  std::uint64_t head = 0;              // sequence of the newest committed frame
  std::uint32_t wake_count = 0;        // the value last stored into wake_futex
  std::vector<std::uint64_t> seqlocks; // per slot, as last stored
  bool frame_open = false;

  divcam_shm_header& header() const { return *static_cast<divcam_shm_header*>(mapping.data()); }
  std::uint64_t index(std::uint64_t sequence) const { return (sequence - 1) % config.slots; }
  divcam_shm_slot& slot(std::uint64_t sequence) const {
    return const_cast<divcam_shm_slot&>(
        detail::slot_at(mapping.data(), geometry.layout, sequence));
  }
  void wake() {
    detail::store(header().wake_futex, ++wake_count);
    detail::futex_wake_all(header().wake_futex);
  }
};

Producer Producer::create(std::string_view name, const ProducerConfig& config) {
  const Geometry geometry = check_config(config);
  const std::optional<gid_t> gid = group_id(config.group);
  auto s = std::make_unique<State>();
  s->name = detail::object_name(name);
  s->geometry = geometry;
  s->config = config;

  std::optional<Predecessor> predecessor;
  for (int attempt = 0; !s->fd; ++attempt) {
    s->fd = Fd(shm_open(s->name.c_str(), O_RDWR | O_CREAT | O_EXCL, 0600));
    if (s->fd) break;
    if (errno != EEXIST || attempt == 3)
      throw Error("shared memory " + s->name + ": cannot create: " + detail::errno_text(errno));
    if (auto p = take_over(s->name)) predecessor = std::move(p);
  }
  const int fd = s->fd.get();
  auto fail = [&](const std::string& what) {
    const int error = errno;
    shm_unlink(s->name.c_str());
    throw Error("shared memory " + s->name + ": " + what + ": " + detail::errno_text(error));
  };
  if (!detail::try_lock_producer(fd)) fail("another producer locked the new segment");
  if (gid && fchown(fd, static_cast<uid_t>(-1), *gid) != 0)
    fail("cannot give it to group \"" + config.group + "\"");
  if (fchmod(fd, config.mode) != 0) fail("cannot set its mode");
  try {
    detail::reserve(fd, geometry.layout.segment_size);  // sizes it, every page allocated
  } catch (const Error& e) {
    shm_unlink(s->name.c_str());
    throw Error("shared memory " + s->name + ": " + e.what());
  }
  s->mapping = Mapping(fd, geometry.layout.segment_size, true);

  // A fresh object is zero-filled: only the non-zero fields are written, magic last.
  divcam_shm_header& h = s->header();
  h.abi_version = DIVCAM_SHM_ABI_VERSION;
  h.header_size = DIVCAM_SHM_HEADER_SIZE;
  h.slot_header_size = DIVCAM_SHM_SLOT_HEADER_SIZE;
  h.slot_count = config.slots;
  h.slot_size = geometry.layout.slot_size;
  h.slots_offset = geometry.layout.slots_offset;
  h.segment_size = geometry.layout.segment_size;
  h.pixel_capacity = geometry.pixel_capacity;
  h.fourcc = image::fourcc(config.format);
  h.width = static_cast<std::uint32_t>(config.width);
  h.height = static_cast<std::uint32_t>(config.height);
  h.stride = static_cast<std::uint32_t>(geometry.stride);
  const std::int64_t now = detail::realtime_ns();
  s->epoch = std::max(static_cast<std::uint64_t>(now), predecessor ? predecessor->epoch + 1 : 0);
  s->seqlocks.assign(config.slots, 0);
  h.epoch = s->epoch;
  h.producer_pid = static_cast<std::int32_t>(getpid());
  h.created_realtime_ns = now;
  h.heartbeat_ns = detail::monotonic_ns();
  h.state = DIVCAM_SHM_STATE_LIVE;
  detail::store(h.magic, DIVCAM_SHM_MAGIC);

  if (predecessor) {
    divcam_shm_header& old = *predecessor->header();
    detail::store(old.state, DIVCAM_SHM_STATE_REPLACED);
    std::atomic_ref<std::uint32_t>(old.wake_futex).fetch_add(1, std::memory_order_release);
    detail::futex_wake_all(old.wake_futex);
  }
  return Producer(std::move(s));
}

void Producer::remove(std::string_view name) {
  const std::string object = detail::object_name(name);
  if (shm_unlink(object.c_str()) != 0 && errno != ENOENT)
    throw Error("shared memory " + object + ": cannot unlink: " + detail::errno_text(errno));
}

Producer::Producer(std::unique_ptr<State> state) : s_(std::move(state)) {}
Producer::Producer(Producer&&) noexcept = default;
Producer& Producer::operator=(Producer&&) noexcept = default;

Producer::~Producer() {
  if (!s_) return;
  detail::store(s_->header().state, DIVCAM_SHM_STATE_CLOSED);
  s_->wake();
}

SlotWriter Producer::begin_frame() {
  const std::uint64_t sequence = s_->head + 1;
  divcam_shm_slot& slot = s_->slot(sequence);
  if (!s_->frame_open) {
    // Odd seqlock first, then the pixels: readers of the old frame see the change.
    detail::store(slot.seqlock, ++s_->seqlocks[s_->index(sequence)], std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    s_->frame_open = true;
  }
  auto* pixels = reinterpret_cast<std::uint8_t*>(&slot) + DIVCAM_SHM_SLOT_HEADER_SIZE;
  return {pixels, s_->geometry.stride, s_->geometry.pixel_capacity, sequence, &s_->header()};
}

std::uint64_t Producer::commit_frame(const FrameMeta& meta, const Measurement& measurement) {
  if (!s_->frame_open) throw Error("shared memory: commit_frame without begin_frame");
  const Geometry& g = s_->geometry;
  std::uint64_t bytes = meta.pixel_bytes;
  if (bytes == 0) {
    if (g.full_frame_bytes == 0)
      throw Error("shared memory: a compressed frame needs FrameMeta::pixel_bytes");
    bytes = g.full_frame_bytes;
  }
  if (bytes > g.pixel_capacity)
    throw Error("shared memory: frame of " + std::to_string(bytes) + " bytes exceeds the slot's " +
                std::to_string(g.pixel_capacity));
  if (measurement.rails_valid > DIVCAM_SHM_RAIL_COUNT)
    throw Error("shared memory: rails_valid = " + std::to_string(measurement.rails_valid) +
                ", allowed 0 to 4");

  const ProducerConfig& c = s_->config;
  const std::uint64_t sequence = s_->head + 1;
  divcam_shm_slot& slot = s_->slot(sequence);
  divcam_shm_frame frame{};
  frame.sequence = sequence;
  frame.capture_ns = meta.capture_ns;
  frame.publish_ns = detail::monotonic_ns();
  frame.source_sequence = meta.source_sequence;
  frame.fourcc = image::fourcc(c.format);
  frame.width = static_cast<std::uint32_t>(c.width);
  frame.height = static_cast<std::uint32_t>(c.height);
  frame.stride = static_cast<std::uint32_t>(g.stride);
  frame.pixel_bytes = bytes;
  frame.alpha = meta.alpha;
  frame.measurement = measurement;
  frame.geometry = meta.geometry;
  std::memcpy(&slot.frame, &frame, sizeof frame);
  // Even again: the frame is complete.
  detail::store(slot.seqlock, ++s_->seqlocks[s_->index(sequence)]);
  s_->head = sequence;
  divcam_shm_header& h = s_->header();
  detail::store(h.head_sequence, sequence);
  detail::store(h.heartbeat_ns, frame.publish_ns);
  s_->frame_open = false;
  s_->wake();
  return sequence;
}

void Producer::heartbeat() { detail::store(s_->header().heartbeat_ns, detail::monotonic_ns()); }

const std::string& Producer::name() const { return s_->name; }
std::uint64_t Producer::epoch() const { return s_->epoch; }
int Producer::width() const { return s_->config.width; }
int Producer::height() const { return s_->config.height; }
const divcam_shm_header& Producer::header() const { return s_->header(); }

}  // namespace divcam::shm
