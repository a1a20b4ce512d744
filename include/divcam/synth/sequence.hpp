// Synthetic frames as the tool and the live source make them: one settings struct for a
// board or rails scene, optional motion (the board waved in front of the camera, the
// camera driving along the track), and the truth of every frame as JSON.
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>

#include "divcam/board/board.hpp"
#include "divcam/synth/board_scene.hpp"
#include "divcam/synth/rails_scene.hpp"

namespace divcam::synth {

enum class SceneKind { board, rails };

struct SynthSettings {
  SceneKind scene = SceneKind::board;
  Camera camera;  // size, c, lens, distortion-center offset (the pose comes from the scene)
  // Board scenes: the board, its share of the image height and its turn (radians).
  board::BoardSpec board;
  double coverage = 0.7;
  double board_yaw = 0.35;
  double board_pitch = -0.25;
  double board_roll = 0.08;
  Occlusion occlusion;  // a hand or arm in front of the board (board_scene.hpp)
  // Rails scenes.
  RailsSpec rails;
  RailsView view = RailsView::cab();
  // Both.
  Effects effects;
  RenderOptions render;
  bool motion = false;  // frame i shows time i / fps of the motion
  double fps = 30.0;
  double speed = 8.0;   // rails: metres per second along the track
  // rails: seconds the shutter is open; each frame blurs over the drive's velocity x shutter
  // (render_frame sets view.shutter_travel from it, also without motion).
  double shutter = 0.0;
  // > 0: make the motion periodic with this period in seconds (board waves of the period
  // and its harmonics; the rails camera advances a whole number of sleepers per period),
  // so that a loop of period * fps frames repeats without a seam.
  double motion_period = 0.0;

  // Throws divcam::Error for any invalid part (occlusion needs a board scene).
  void validate() const;
};

struct SynthFrame {
  cv::Mat image;          // CV_8UC1, or CV_8UC3 with render.colour (CV_16U above 8 bits)
  nlohmann::json truth;   // every parameter and the scene's truth (truth_json.hpp)
};

// Frame `index` of the settings' sequence (index 0 without motion is the still scene).
SynthFrame render_frame(const SynthSettings& settings, int index = 0);

// Sets one setting from text, as in "synth:rails?alpha=-0.2&distance=4.5": keys size
// (WxH), c, alpha, brown (K1,K2), iterated (A1,A2), offset (DX,DY), board (a tags:/kalibr:
// spec), style, coverage, yaw, pitch, roll (degrees; the board's or the rails camera's),
// distance, gauge, view (cab|pole), height, lateral, noise, blur, motion_blur (L or
// L,DEGREES), light_ramp (R or R,DEGREES), vignetting, jpeg, exposure, seed,
// supersampling, colour (0|1), motion (0|1), fps, speed, shutter.
// Throws divcam::Error naming the key and the allowed values.
void apply_setting(SynthSettings& settings, std::string_view key, std::string_view value);

}  // namespace divcam::synth
