// The live synthetic camera: a FrameSource that delivers rendered frames at a set
// rate (the embedded default when no camera exists).
//
// spec: "board", "rails" or "demo" (board frames first, for calibration, then rails),
// optionally followed by ?key=value&... with the keys of synth::apply_setting plus
//   format   pixel format of the frames, any of image::format_names() (default YUYV)
//   loop     frames rendered once and then repeated (default 60; the motion is made
//            periodic over them so the loop has no seam)
//   board_frames   demo: how many board frames precede the rails (default 60)
// e.g. "rails?alpha=-0.2&distance=4.5&size=640x360&fps=15". Defaults: 640x360, 15 fps,
// motion on, 2x2 supersampling.
//
// Frames carry increasing sequence numbers from 0 and CLOCK_MONOTONIC timestamps of their
// due time; frames are rendered ahead on a background thread.
#pragma once

#include <memory>
#include <string>

#include "divcam/capture/frame_source.hpp"

namespace divcam::capture {

// Throws divcam::Error for an unknown scene or setting.
std::unique_ptr<FrameSource> open_synth_source(const std::string& spec, const SourceOptions& options = {});

}  // namespace divcam::capture
