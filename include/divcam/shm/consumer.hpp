// The C++ consumer of a camera's shared-memory segment (docs/shm-protocol.md), C++20, in
// the shared library libdivcam-shm (pkg-config divcam-shm; CMake find_package(divcam-shm),
// target divcam::shm).
//
// It maps the segment read-only, so it cannot disturb the producer or other consumers.
// Reads copy a frame out of its slot under the slot's seqlock and retry on a torn copy;
// `missed` says exactly how many frames of the epoch went by unread. Waiting sleeps on
// the header's futex word (no polling). When the producer exits or is replaced, the
// consumer drains what is left and re-attaches to the new segment (`reattached`).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>
#include <sys/types.h>

#include "divcam/image/frame.hpp"
#include "divcam/shm_abi.h"

namespace divcam::shm {

struct FrameRecord {
  divcam_shm_frame frame{};   // the slot's record: sequence, timestamps, format, measurement
  std::uint64_t missed = 0;   // frames of this epoch published since the previous read and
                              // not returned (overwritten, or skipped by latest())
  std::uint64_t epoch = 0;    // the producer epoch the frame belongs to
  bool reattached = false;    // first frame from a segment that replaced the previous one
};

struct ReceivedFrame : FrameRecord {
  std::vector<std::uint8_t> pixels;  // frame.pixel_bytes bytes
  // The pixels as an image frame; throws divcam::Error for a fourcc divcam does not know
  // or a record whose frame size does not fit its pixels.
  image::FrameView view() const;
};

struct ConsumerStats {
  std::uint64_t frames = 0;       // frames returned
  std::uint64_t missed = 0;       // sum of `missed`
  std::uint64_t torn_reads = 0;   // copies discarded because the producer rewrote the slot
  std::uint64_t reattaches = 0;
};

struct ConsumerOptions {
  // A segment is trusted only if it is owned by this process's effective user, root, or
  // this uid (the producer's, e.g. the user divcamd runs as), and nobody else may write it.
  std::optional<uid_t> producer_uid;
};

enum class ReadMode {
  Next,    // the frame after the last one returned (the oldest still in the ring if lagging)
  Latest,  // the newest frame (frames in between count as missed)
};

class Consumer {
 public:
  // Opens "/NAME" read-only, waiting up to `timeout` (negative: no limit; checked every
  // 10 ms) for it to appear. Throws divcam::Error for a segment of an untrusted owner
  // (ConsumerOptions) or whose header does not describe the object it is in.
  // The first read returns the newest frame published before attaching, if any.
  static Consumer attach(std::string_view name, std::chrono::nanoseconds timeout = {},
                         const ConsumerOptions& options = {});

  Consumer(Consumer&&) noexcept;
  Consumer& operator=(Consumer&&) noexcept;
  ~Consumer();

  // Waits up to `timeout` (negative: no limit) for a frame; false on timeout, also when
  // the slots holding the wanted frames stay in the middle of a write.
  bool next(ReceivedFrame& out, std::chrono::nanoseconds timeout);
  bool latest(ReceivedFrame& out, std::chrono::nanoseconds timeout);
  // The same into caller memory: copies min(pixel_bytes, pixels.size()) bytes (none for an
  // empty span, e.g. a consumer of measurements only).
  bool read(ReadMode mode, std::chrono::nanoseconds timeout, FrameRecord& out,
            std::span<std::uint8_t> pixels);

  const divcam_shm_header& header() const;  // read-only mapping of the current segment
  std::uint64_t epoch() const;
  // Whether a producer holds the segment's lock (false once it has exited or died).
  bool producer_alive() const;
  std::int64_t heartbeat_age_ns() const;     // CLOCK_MONOTONIC now minus the heartbeat
  const ConsumerStats& stats() const;
  const std::string& name() const;

 private:
  struct State;
  explicit Consumer(std::unique_ptr<State> state);
  std::unique_ptr<State> s_;
};

}  // namespace divcam::shm
