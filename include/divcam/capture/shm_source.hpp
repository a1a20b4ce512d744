// The live service as a source: `shm:NAME` reads the frames a running divcamd publishes
// into its shared-memory segment NAME (docs/shm-protocol.md) through the consumer
// library, so that a recording or a measurement of the live service competes with nobody
// for the camera.
//
// URI: shm:NAME[?producer_uid=UID][&wait_s=SECONDS] (the options in either order), NAME
// the daemon's publish.shm_name, UID the user divcamd runs as when it is neither this user
// nor root (the consumer trusts no other owner's segment), SECONDS how long to wait for a
// frame (default 10).
//
// Frames carry the producer's capture time (frame.capture_ns, CLOCK_MONOTONIC) and its
// sequence; frames published while the reader was behind count as sequence gaps. When a
// new producer replaces the segment (a restart), reading goes on in its frames with
// sequences continuing from the last one delivered. When no frame comes for wait_s and no
// producer holds the segment (divcamd stopped or died), read() throws saying so.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "divcam/capture/frame_source.hpp"

namespace divcam::capture {

struct ShmUri {
  std::string name;                  // the segment, without the leading '/'
  std::optional<uid_t> producer_uid; // producer_uid=
  // wait_s=: longer by default than a restart of divcamd takes (systemd waits
  // RestartSec = 2 s, then the camera opens and the first frame comes).
  std::chrono::seconds wait{10};
};

// Throws divcam::Error naming the URI and the option: no name, an unknown or repeated
// option, a producer_uid that is not a user id, a wait_s outside 1 to 3600.
ShmUri parse_shm_uri(const std::string& uri);

// Attaches to the segment and waits for its first frame, both within wait_s; throws
// divcam::Error for a missing segment, one without a running producer or without
// frames, one the consumer refuses (an untrusted owner, another ABI version: the
// consumer library's message).
std::unique_ptr<FrameSource> open_shm_source(const std::string& uri, const SourceOptions& options = {});

}  // namespace divcam::capture
