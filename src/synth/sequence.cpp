#include "divcam/synth/sequence.hpp"

#include <charconv>
#include <cmath>
#include <numbers>
#include <string>
#include <tuple>

#include "divcam/core/error.hpp"
#include "divcam/synth/truth_json.hpp"

namespace divcam::synth {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

double wave(double t, double period, double phase = 0.0) {
  return std::sin(2.0 * std::numbers::pi * t / period + phase);
}

[[noreturn]] void bad(std::string_view key, std::string_view value, std::string_view allowed) {
  throw Error("synth setting " + std::string(key) + "='" + std::string(value) + "': expected " + std::string(allowed));
}

double number(std::string_view key, std::string_view text) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) bad(key, text, "a number");
  return value;
}

int integer(std::string_view key, std::string_view text) {
  int value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) bad(key, text, "an integer");
  return value;
}

std::pair<double, double> pair(std::string_view key, std::string_view text, char separator) {
  const auto split = text.find(separator);
  if (split == std::string_view::npos) bad(key, text, std::string("two numbers A") + separator + "B");
  return {number(key, text.substr(0, split)), number(key, text.substr(split + 1))};
}

// "A" or "A,DEGREES" (0 degrees when left out) -> (A, radians).
std::pair<double, double> with_angle(std::string_view key, std::string_view text) {
  if (text.find(',') == std::string_view::npos) return {number(key, text), 0.0};
  const auto [a, degrees] = pair(key, text, ',');
  return {a, degrees * kDegree};
}

bool flag(std::string_view key, std::string_view text) {
  if (text == "1" || text == "true" || text == "yes") return true;
  if (text == "0" || text == "false" || text == "no") return false;
  bad(key, text, "0 or 1");
}

}  // namespace

void SynthSettings::validate() const {
  camera.validate();
  effects.validate();
  if (render.supersampling < 1 || render.supersampling > 16)
    throw Error("supersampling " + std::to_string(render.supersampling) + ": must be in [1, 16]");
  if (!(fps > 0.0 && fps <= 1000.0)) throw Error("fps " + std::to_string(fps) + ": must be in (0, 1000]");
  if (!(std::abs(speed) <= 100.0)) throw Error("speed " + std::to_string(speed) + ": must be within +-100 m/s");
  if (!(shutter >= 0.0 && shutter <= 0.1)) throw Error("shutter " + std::to_string(shutter) + ": must be in [0, 0.1] seconds");
  if (!(motion_period >= 0.0 && motion_period <= 3600.0))
    throw Error("motion period " + std::to_string(motion_period) + ": must be in [0, 3600] seconds");
  occlusion.validate();
  if (scene == SceneKind::board) {
    board::validate(board);
    if (!(coverage > 0.0 && coverage <= 10.0))
      throw Error("board coverage " + std::to_string(coverage) + ": must be in (0, 10]");
  } else {
    rails.validate();
    view.pose();  // checks the pitch
    if (occlusion.fraction > 0.0) throw Error("occlusion needs a board scene");
  }
}

SynthFrame render_frame(const SynthSettings& s, int index) {
  s.validate();
  const double t = s.motion ? index / s.fps : 0.0;
  const bool periodic = s.motion_period > 0.0;
  // Wave periods: free ones, or the loop period and its harmonics.
  auto period = [&](double free, int harmonic) { return periodic ? s.motion_period / harmonic : free; };
  const double swing = s.motion ? 1.0 : 0.0;
  SynthFrame frame;
  if (s.scene == SceneKind::board) {
    // The board waved in front of the camera: slow turns and a little push and pull.
    const board::Board board(s.board);
    const Pose pose = frame_board(s.camera, board, s.coverage * (1.0 + 0.12 * swing * wave(t, period(6.2, 2))),
                                  s.board_yaw + 0.35 * swing * wave(t, period(4.0, 1)),
                                  s.board_pitch + 0.25 * swing * wave(t, period(5.3, 2), 1.0),
                                  s.board_roll + 0.15 * swing * wave(t, period(7.1, 3), 2.0));
    BoardRendering r = render_board(s.camera, board, pose, s.effects, s.render, {}, s.occlusion);
    frame.image = std::move(r.image);
    frame.truth = to_json(r.truth);
  } else {
    // Driving along the track, with the cab's sway and bounce.
    RailsView view = s.view;
    double velocity = s.speed;
    if (periodic)
      velocity = std::round(s.speed * s.motion_period / s.rails.sleeper_spacing) * s.rails.sleeper_spacing / s.motion_period;
    view.along += swing * velocity * t;
    view.yaw += 0.01 * swing * wave(t, period(3.0, 2));
    view.roll += 0.005 * swing * wave(t, period(2.3, 3));
    view.height += 0.02 * swing * wave(t, period(1.7, 5));
    view.shutter_travel = std::abs(velocity) * s.shutter;
    RailsRendering r = render_rails(s.camera, s.rails, view, s.effects, s.render);
    frame.image = std::move(r.image);
    frame.truth = to_json(r.truth);
  }
  frame.truth["effects"] = to_json(s.effects);
  const cv::Vec3d light = light_gain_plane(s.effects, s.camera.width, s.camera.height);
  frame.truth["effects"]["light_gain_plane"] = {light[0], light[1], light[2]};
  frame.truth["render"] = {{"supersampling", s.render.supersampling}, {"adaptive", s.render.adaptive},
                           {"colour", s.render.colour}};
  frame.truth["frame"] = {{"index", index}, {"time_s", t}, {"motion", s.motion}, {"motion_period_s", s.motion_period}};
  return frame;
}

void apply_setting(SynthSettings& s, std::string_view key, std::string_view value) {
  const bool board = s.scene == SceneKind::board;
  if (key == "size") {
    const auto x = value.find('x');
    if (x == std::string_view::npos) bad(key, value, "WxH, e.g. 1280x720");
    s.camera.width = integer(key, value.substr(0, x));
    s.camera.height = integer(key, value.substr(x + 1));
  } else if (key == "c") {
    s.camera.c = number(key, value);
  } else if (key == "alpha") {
    s.camera.lens = DivisionLens{number(key, value)};
  } else if (key == "brown") {
    const auto [k1, k2] = pair(key, value, ',');
    s.camera.lens = BrownLens{k1, k2};
  } else if (key == "iterated") {
    const auto [a1, a2] = pair(key, value, ',');
    s.camera.lens = IteratedLens{a1, a2};
  } else if (key == "offset") {
    const auto [dx, dy] = pair(key, value, ',');
    s.camera.center_offset_px = Vec2(dx, dy);
  } else if (key == "board") {
    s.board = board::parse_board_spec(value);
  } else if (key == "style") {
    const auto style = board::parse_board_style(value);
    if (!style) bad(key, value, "standard or kalibr");
    s.board.style = *style;
  } else if (key == "coverage") {
    s.coverage = number(key, value);
  } else if (key == "yaw") {
    (board ? s.board_yaw : s.view.yaw) = number(key, value) * kDegree;
  } else if (key == "pitch") {
    (board ? s.board_pitch : s.view.pitch) = number(key, value) * kDegree;
  } else if (key == "roll") {
    (board ? s.board_roll : s.view.roll) = number(key, value) * kDegree;
  } else if (key == "distance") {
    s.rails.track_distance = number(key, value);
  } else if (key == "gauge") {
    s.rails.gauge = number(key, value);
  } else if (key == "view") {
    if (value == "cab") {
      s.view = RailsView::cab();
    } else if (value == "pole") {
      s.view = RailsView::pole();
    } else {
      bad(key, value, "cab or pole");
    }
  } else if (key == "height") {
    s.view.height = number(key, value);
  } else if (key == "lateral") {
    s.view.lateral = number(key, value);
  } else if (key == "noise") {
    s.effects.noise_sigma = number(key, value);
  } else if (key == "blur") {
    s.effects.blur_sigma = number(key, value);
  } else if (key == "motion_blur") {
    std::tie(s.effects.motion_blur_length, s.effects.motion_blur_angle) = with_angle(key, value);
  } else if (key == "light_ramp") {
    std::tie(s.effects.light_ramp, s.effects.light_ramp_angle) = with_angle(key, value);
  } else if (key == "vignetting") {
    s.effects.vignetting = number(key, value);
  } else if (key == "jpeg") {
    s.effects.jpeg_quality = integer(key, value);
  } else if (key == "exposure") {
    s.effects.exposure = number(key, value);
  } else if (key == "seed") {
    s.effects.seed = static_cast<std::uint64_t>(integer(key, value));
  } else if (key == "supersampling") {
    s.render.supersampling = integer(key, value);
  } else if (key == "colour" || key == "color") {
    s.render.colour = flag(key, value);
  } else if (key == "motion") {
    s.motion = flag(key, value);
  } else if (key == "fps") {
    s.fps = number(key, value);
  } else if (key == "speed") {
    s.speed = number(key, value);
  } else if (key == "shutter") {
    s.shutter = number(key, value);
  } else {
    throw Error("unknown synth setting '" + std::string(key) +
                "' (allowed: size, c, alpha, brown, iterated, offset, board, style, coverage, yaw, pitch, roll, "
                "distance, gauge, view, height, lateral, noise, blur, motion_blur, light_ramp, vignetting, jpeg, "
                "exposure, seed, supersampling, colour, motion, fps, speed, shutter)");
  }
}

}  // namespace divcam::synth
