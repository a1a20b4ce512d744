#include "divcam/shm/consumer.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <optional>
#include <thread>

#include "divcam/core/error.hpp"
#include "divcam/image/pixel_format.hpp"
#include "segment.hpp"

namespace divcam::shm {

using detail::Fd;
using detail::Mapping;
using std::chrono::nanoseconds;
using Clock = std::chrono::steady_clock;

namespace {

// Now + timeout, saturating; a negative timeout is no limit (time_point::max()).
Clock::time_point deadline_after(nanoseconds timeout) {
  const Clock::time_point now = Clock::now();
  if (timeout.count() < 0 || timeout > Clock::time_point::max() - now) return Clock::time_point::max();
  return now + timeout;
}

struct Segment {
  Fd fd;
  Mapping mapping;
  detail::Layout layout;  // from the validated header: the mapping is never asked again
  std::uint64_t epoch = 0;
  dev_t device = 0;
  ino_t inode = 0;

  const divcam_shm_header& header() const {
    return *static_cast<const divcam_shm_header*>(mapping.data());
  }
  bool same_object(const Segment& o) const { return device == o.device && inode == o.inode; }
};

// Opens the segment read-only: O_RDONLY and PROT_READ, so that neither a write through
// the mapping nor mprotect(PROT_WRITE) can succeed. nullopt (with `why`) while it does
// not exist or is still being created; divcam::Error if its owner is not trusted or it
// is not a valid segment.
std::optional<Segment> open_segment(const std::string& object, const ConsumerOptions& options,
                                    std::string& why) {
  Segment s;
  s.fd = Fd(shm_open(object.c_str(), O_RDONLY, 0));
  if (!s.fd) {
    if (errno != ENOENT)
      throw Error("shared memory " + object + ": cannot open: " + detail::errno_text(errno));
    why = "does not exist (is the producer running?)";
    return std::nullopt;
  }
  struct stat st{};
  if (fstat(s.fd.get(), &st) != 0)
    throw Error("shared memory " + object + ": fstat: " + detail::errno_text(errno));
  if (const std::string problem = detail::check_owner(st.st_uid, st.st_mode, options.producer_uid);
      !problem.empty())
    throw Error("shared memory " + object + " is not trusted: " + problem);
  s.device = st.st_dev;
  s.inode = st.st_ino;
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size < sizeof(divcam_shm_header)) {
    why = "is still being created";
    return std::nullopt;
  }
  s.mapping = Mapping(s.fd.get(), size, false);
  const divcam_shm_header header = detail::snapshot(s.header());
  const std::string problem = detail::check_header(header, size);
  if (problem == detail::kNotReady) {
    why = "is still being created";
    return std::nullopt;
  }
  if (!problem.empty()) throw Error("shared memory " + object + ": " + problem);
  s.layout = detail::layout_of(header);
  s.epoch = header.epoch;
  return s;
}

}  // namespace

image::FrameView ReceivedFrame::view() const {
  const auto format = image::from_fourcc(frame.fourcc);
  if (!format) {
    char code[5] = {};
    std::memcpy(code, &frame.fourcc, 4);
    throw Error(std::string("shared memory frame has pixel format \"") + code +
                "\", which divcam does not know");
  }
  const image::FrameView view{*format, static_cast<int>(frame.width),
                              static_cast<int>(frame.height), frame.stride,
                              {pixels.data(), pixels.size()}};
  if (!image::is_compressed(*format) &&
      (frame.width < 1 || frame.height < 1 || frame.width > 65535 || frame.height > 65535 ||
       frame.stride < image::min_stride(*format, view.width) ||
       image::frame_bytes(*format, view.width, view.height, frame.stride) > pixels.size()))
    throw Error("shared memory frame " + std::to_string(frame.sequence) + " says " +
                std::to_string(frame.width) + "x" + std::to_string(frame.height) + " stride " +
                std::to_string(frame.stride) + ", which its " + std::to_string(pixels.size()) +
                " pixel bytes do not hold");
  return view;
}

struct Consumer::State {
  std::string name;
  ConsumerOptions options;
  Segment segment;
  std::uint64_t last = 0;     // sequence of the last frame returned from this segment
  bool reattached = false;    // the next frame is the first from a new segment
  ConsumerStats stats;

  const divcam_shm_header& header() const { return segment.header(); }

  // Switches to the segment now behind the name if it is another object.
  bool reattach() {
    std::string why;
    std::optional<Segment> next;
    try {
      next = open_segment(name, options, why);
    } catch (const Error&) {
      return false;  // a broken successor: stay on what we have
    }
    if (!next || next->same_object(segment)) return false;
    segment = std::move(*next);
    last = 0;  // every frame of the new epoch counts
    reattached = true;
    ++stats.reattaches;
    return true;
  }

  // Copies the oldest frame after `last` (Next) or the newest (Latest) that is still
  // intact, up to sequence `head`. False if all of them were overwritten or are being
  // written, or if torn copies go on until the deadline.
  template <typename Sink>
  bool copy_frame(ReadMode mode, std::uint64_t head, Clock::time_point deadline,
                  FrameRecord& out, Sink&& sink) {
    const detail::Layout& l = segment.layout;
    std::uint64_t want = mode == ReadMode::Latest ? head : last + 1;
    if (head - want >= l.slot_count) want = head - l.slot_count + 1;  // older ones are gone
    while (want <= head && want != 0) {  // 0: wrapped past a (forged) head of 2^64 - 1
      const divcam_shm_slot& slot = detail::slot_at(segment.mapping.data(), l, want);
      const std::uint64_t before = detail::load(slot.seqlock);
      if (before & 1) {  // being rewritten with a newer frame: `want` is lost
        ++want;
        continue;
      }
      divcam_shm_frame frame;
      std::memcpy(&frame, &slot.frame, sizeof frame);
      const std::span<std::uint8_t> to = sink(std::min(frame.pixel_bytes, l.pixel_capacity));
      if (!to.empty())
        std::memcpy(to.data(), reinterpret_cast<const std::uint8_t*>(&slot) + DIVCAM_SHM_SLOT_HEADER_SIZE,
                    to.size());
      std::atomic_thread_fence(std::memory_order_acquire);
      if (detail::load(slot.seqlock, std::memory_order_relaxed) != before) {
        ++stats.torn_reads;  // retry: the slot is now odd or holds a newer frame
        if (Clock::now() >= deadline) return false;
        continue;
      }
      if (frame.sequence != want) {
        ++want;
        continue;
      }
      out.frame = frame;
      out.missed = want - last - 1;
      out.epoch = segment.epoch;
      out.reattached = std::exchange(reattached, false);
      last = want;
      ++stats.frames;
      stats.missed += out.missed;
      return true;
    }
    return false;
  }

  template <typename Sink>
  bool read(ReadMode mode, nanoseconds timeout, FrameRecord& out, Sink&& sink) {
    const Clock::time_point deadline = deadline_after(timeout);
    for (;;) {
      const divcam_shm_header& h = header();
      // The futex value is taken before looking at the head: a commit in between changes
      // it, so the wait below returns at once instead of missing the wake-up.
      const std::uint32_t wake = detail::load(h.wake_futex);
      const std::uint64_t head = detail::load(h.head_sequence);
      // Wanted frames that are all being rewritten (a producer that died mid-frame leaves
      // its slot odd) are waited for like new ones: until the next commit or the deadline.
      if (head > last && copy_frame(mode, head, deadline, out, sink)) return true;
      // Drained a segment whose producer is gone: move on to its successor, if any.
      if (detail::load(h.state) != DIVCAM_SHM_STATE_LIVE && reattach()) continue;
      nanoseconds remaining{-1};
      if (deadline != Clock::time_point::max()) {
        remaining = deadline - Clock::now();
        if (remaining.count() <= 0) {
          // A segment unlinked and recreated without waking us is found here.
          if (reattach()) continue;
          return false;
        }
      }
      detail::futex_wait(h.wake_futex, wake, remaining);
    }
  }
};

Consumer Consumer::attach(std::string_view name, nanoseconds timeout,
                          const ConsumerOptions& options) {
  auto s = std::make_unique<State>();
  s->name = detail::object_name(name);
  s->options = options;
  const Clock::time_point deadline = deadline_after(timeout);
  for (;;) {
    std::string why;
    if (auto segment = open_segment(s->name, options, why)) {
      s->segment = std::move(*segment);
      break;
    }
    if (Clock::now() >= deadline)
      throw Error("shared memory " + s->name + " " + why);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const std::uint64_t head = detail::load(s->header().head_sequence);
  s->last = head > 0 ? head - 1 : 0;  // frames before attaching are not "missed"
  return Consumer(std::move(s));
}

Consumer::Consumer(std::unique_ptr<State> state) : s_(std::move(state)) {}
Consumer::Consumer(Consumer&&) noexcept = default;
Consumer& Consumer::operator=(Consumer&&) noexcept = default;
Consumer::~Consumer() = default;

namespace {
auto vector_sink(std::vector<std::uint8_t>& pixels) {
  return [&pixels](std::size_t bytes) {
    pixels.resize(bytes);  // capacity only grows: no allocation per frame
    return std::span<std::uint8_t>(pixels);
  };
}
}  // namespace

bool Consumer::next(ReceivedFrame& out, nanoseconds timeout) {
  return s_->read(ReadMode::Next, timeout, out, vector_sink(out.pixels));
}

bool Consumer::latest(ReceivedFrame& out, nanoseconds timeout) {
  return s_->read(ReadMode::Latest, timeout, out, vector_sink(out.pixels));
}

bool Consumer::read(ReadMode mode, nanoseconds timeout, FrameRecord& out,
                    std::span<std::uint8_t> pixels) {
  return s_->read(mode, timeout, out,
                  [&](std::size_t bytes) { return pixels.first(std::min(bytes, pixels.size())); });
}

const divcam_shm_header& Consumer::header() const { return s_->header(); }
std::uint64_t Consumer::epoch() const { return s_->segment.epoch; }
bool Consumer::producer_alive() const { return detail::producer_lock_held(s_->segment.fd.get()); }
std::int64_t Consumer::heartbeat_age_ns() const {
  return detail::monotonic_ns() - detail::load(s_->header().heartbeat_ns);
}
const ConsumerStats& Consumer::stats() const { return s_->stats; }
const std::string& Consumer::name() const { return s_->name; }

}  // namespace divcam::shm
