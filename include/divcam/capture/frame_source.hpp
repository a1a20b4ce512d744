// The one interface every frame producer implements: live cameras (V4L2, libcamera),
// recordings and videos (replay) and the synthetic camera. Everything after the source
// (undistortion, measurement, publishing) is shared.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "divcam/image/frame.hpp"

namespace divcam::capture {

struct SourceInfo {
  std::string uri;        // as given by the user
  std::string backend;    // "v4l2", "libcamera", "replay", "synth", "shm"
  image::PixelFormat format = image::PixelFormat::GREY;
  int width = 0;
  int height = 0;
  double fps = 0.0;       // nominal rate; 0 when unknown
  // What the source knows beyond pixels, e.g. a synthetic scene's ground truth
  // ("truth.alpha", "truth.track_distance_m") or a recording's calibration.
  std::map<std::string, std::string> metadata;
};

// Counters every source keeps; drops are counted by reason.
struct SourceStats {
  std::uint64_t frames = 0;          // frames delivered
  std::uint64_t sequence_gaps = 0;   // frames the source skipped (sequence numbers)
  std::uint64_t corrupt = 0;         // frames dropped as corrupt (e.g. bad MJPEG)
  std::uint64_t timeouts = 0;
  std::uint64_t reconnects = 0;
};

enum class ReadStatus {
  frame,          // `out` holds a new frame
  timeout,        // nothing within the timeout; call again
  end_of_stream,  // a finite source is exhausted (replay without looping)
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;

  virtual SourceInfo info() const = 0;
  // Waits at most `timeout` for the next frame and writes it into `out`, reusing its
  // storage. A fault the source cannot recover from throws divcam::Error.
  virtual ReadStatus read(image::Frame& out, std::chrono::milliseconds timeout) = 0;
  virtual SourceStats stats() const = 0;
};

struct SourceOptions {
  bool loop = false;          // replay: start again at the end
  bool real_time = false;     // replay: pace frames by their timestamps
  std::uint64_t max_frames = 0;  // 0: unlimited
};

// Opens a source from a URI: `synth:rails`, `synth:board`, `file:rec.mcap`, `rec.mcap`,
// `video.mp4`, `image.png`, `frames/*.png`, `v4l2:/dev/video0`, `libcamera:0`, `shm:cam0`
// (a running divcamd's published frames). Images and image sequences carry no time: they
// play as a camera at 30 fps.
// Unknown schemes and unopenable inputs throw divcam::Error naming the URI.
std::unique_ptr<FrameSource> open_source(const std::string& uri, const SourceOptions& options = {});

// A URI's scheme with its colon (`v4l2:`; empty for a path: "clip.mp4", "./a:b") and what
// follows it: the one place a source URI is split (open_source, the backends, the config
// check).
struct SourceUri {
  std::string_view scheme;
  std::string_view rest;
};
SourceUri split_source_uri(std::string_view uri);

}  // namespace divcam::capture
