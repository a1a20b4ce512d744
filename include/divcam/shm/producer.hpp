// The producer side of a camera's shared-memory segment (docs/shm-protocol.md).
//
// One producer per segment name. It never waits for a consumer: a frame is written into
// the oldest slot under that slot's seqlock, committed, and every waiting consumer is
// woken through the header's futex word.
//
// Lifetime: the segment outlives its producer. Destroying a Producer marks the segment
// CLOSED and wakes the consumers, but does not unlink it, so attached consumers keep
// their mapping and the last frames; the next Producer::create with the same name
// replaces it (consumers re-attach), and Producer::remove unlinks it explicitly.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "divcam/image/pixel_format.hpp"
#include "divcam/shm_abi.h"

namespace divcam::shm {

struct ProducerConfig {
  std::uint32_t slots = 4;                                 // ring size N, 2 to 1024
  int width = 0;
  int height = 0;
  image::PixelFormat format = image::PixelFormat::BGR24;
  std::size_t stride = 0;          // bytes per row of plane 0; 0: the minimum for the width
  std::size_t pixel_capacity = 0;  // bytes per slot; 0: one frame (required for MJPEG)
  mode_t mode = 0640;              // owner read+write required; no write for group or others
  std::string group;               // owner group by name; "": the process's effective group
};

// Where begin_frame() lets the caller write the frame's pixels (straight into the slot).
struct SlotWriter {
  std::uint8_t* pixels = nullptr;
  std::size_t stride = 0;
  std::size_t capacity = 0;        // bytes writable at `pixels`
  std::uint64_t sequence = 0;      // the sequence commit_frame will publish
  const divcam_shm_header* header = nullptr;
};

struct FrameMeta {
  std::int64_t capture_ns = 0;     // CLOCK_MONOTONIC
  std::uint64_t source_sequence = 0;
  double alpha = 0.0;              // the alpha the frame was undistorted with (Eq. 3)
  std::size_t pixel_bytes = 0;     // bytes written; 0: the whole frame (uncompressed formats)
  divcam_shm_geometry geometry{};  // where the pixels are in the lens's coordinates
};

using Measurement = divcam_shm_measurement;

class Producer {
 public:
  // Creates the segment "/NAME" with all its pages allocated (a full /dev/shm is an error
  // naming the bytes needed and free). An existing segment whose producer is alive is an
  // error (naming its pid); one left by a dead or exited producer is taken over: marked
  // REPLACED, unlinked and recreated, and its waiting consumers are woken to re-attach.
  // Only a divcam segment of this ABI, this user and writable by nobody else is taken
  // over; any other object is refused, saying what it is.
  static Producer create(std::string_view name, const ProducerConfig& config);
  // Unlinks "/NAME" (consumers keep what they mapped). No error if it does not exist.
  static void remove(std::string_view name);

  Producer(Producer&&) noexcept;
  Producer& operator=(Producer&&) noexcept;
  ~Producer();

  // Opens the next frame: its slot is marked as being written until commit_frame. Calling
  // it again before committing returns the same slot (a frame abandoned after an error is
  // simply begun again).
  SlotWriter begin_frame();
  // Publishes the open frame and wakes the consumers; returns its sequence. Throws if no
  // frame is open or pixel_bytes exceeds the slot's capacity.
  std::uint64_t commit_frame(const FrameMeta& meta, const Measurement& measurement = {});
  // Records that the producer is alive while no frame comes (e.g. the source stalls).
  void heartbeat();

  const std::string& name() const;
  std::uint64_t epoch() const;
  // The frame size it was created for, from its own memory: the header below is in the
  // shared mapping, which others may have written, and is for looking at what consumers see.
  int width() const;
  int height() const;
  const divcam_shm_header& header() const;

 private:
  struct State;
  explicit Producer(std::unique_ptr<State> state);
  std::unique_ptr<State> s_;
};

}  // namespace divcam::shm
