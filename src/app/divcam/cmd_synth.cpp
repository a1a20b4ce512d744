// `divcam synth board|rails`: renders synthetic camera images with exact ground truth
// (a JSON file beside every output).
#include <charconv>
#include <cmath>
#include <iostream>
#include <memory>
#include <numbers>

#include "command.hpp"
#include "progress.hpp"
#include "divcam/board/board.hpp"
#include "divcam/core/error.hpp"
#include "divcam/image/pixel_format.hpp"
#include "divcam/synth/output.hpp"
#include "divcam/synth/sequence.hpp"
#include "output.hpp"
#include "size_option.hpp"

namespace divcam::cli {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

struct SynthOptions {
  std::string scene;
  std::string output;
  std::string size = "1280x720";
  double c = 1.2;
  std::optional<double> alpha;
  std::vector<double> brown, iterated, offset;
  // board
  std::string board;
  std::string style;
  std::optional<int> rows, cols, first_id;
  std::optional<double> tag_size, spacing;
  std::string family;
  double coverage = 0.7;
  std::optional<double> yaw, pitch, roll;  // degrees
  std::string occlude;                     // FRACTION[,SIDE]
  // rails
  double distance = 4.5, gauge = 1.5;
  std::string view = "cab";
  std::optional<double> height, lateral;
  std::vector<double> tracks, track_slopes;
  std::vector<std::string> decoys;  // KIND:X
  double curve_radius = 0.0, curve_start = 40.0;
  // effects and output
  synth::Effects effects;
  std::vector<double> motion_blur, light_ramp;  // L[,DEGREES], R[,DEGREES]
  int supersampling = 4;
  bool colour = false, motion = false, json = false;
  int frames = 1;
  double fps = 30.0, speed = 8.0, shutter = 0.0;
  std::string format;
};

template <typename T>
std::vector<T> exactly_two(const std::vector<T>& values, const char* what) {
  if (values.size() != 2) throw Error(std::string(what) + " takes two numbers");
  return values;
}

// "A[,DEGREES]" (CLI11 has split and parsed it) -> A and radians.
void set_with_angle(const std::vector<double>& values, double& value, double& angle) {
  if (values.empty()) return;
  value = values[0];
  angle = values.size() > 1 ? values[1] * kDegree : 0.0;
}

synth::Occlusion parse_occlusion(const std::string& text) {
  const auto comma = text.find(',');
  const std::string fraction = text.substr(0, comma);
  synth::Occlusion occlusion;
  const auto [end, ec] = std::from_chars(fraction.data(), fraction.data() + fraction.size(), occlusion.fraction);
  if (ec != std::errc() || end != fraction.data() + fraction.size())
    throw Error("--occlude '" + text + "': expected FRACTION[,SIDE], e.g. 0.3,right");
  if (comma != std::string::npos) {
    const auto side = synth::parse_side(text.substr(comma + 1));
    if (!side) throw Error("--occlude side '" + text.substr(comma + 1) + "': expected left, right, top or bottom");
    occlusion.side = *side;
  }
  return occlusion;
}

synth::SynthSettings settings_from(const SynthOptions& o) {
  synth::SynthSettings s;
  if (o.scene == "board") {
    s.scene = synth::SceneKind::board;
  } else if (o.scene == "rails") {
    s.scene = synth::SceneKind::rails;
  } else {
    throw Error("scene '" + o.scene + "': expected board or rails");
  }
  const auto [width, height] = parse_size(o.size);
  s.camera.width = width;
  s.camera.height = height;
  s.camera.c = o.c;
  const int lenses = (o.alpha ? 1 : 0) + (o.brown.empty() ? 0 : 1) + (o.iterated.empty() ? 0 : 1);
  if (lenses > 1) throw Error("give one lens: --alpha, --brown or --iterated");
  if (o.alpha) s.camera.lens = synth::DivisionLens{*o.alpha};
  if (!o.brown.empty()) {
    const auto k = exactly_two(o.brown, "--brown");
    s.camera.lens = synth::BrownLens{k[0], k[1]};
  }
  if (!o.iterated.empty()) {
    const auto a = exactly_two(o.iterated, "--iterated");
    s.camera.lens = synth::IteratedLens{a[0], a[1]};
  }
  if (!o.offset.empty()) {
    const auto d = exactly_two(o.offset, "--center-offset");
    s.camera.center_offset_px = synth::Vec2(d[0], d[1]);
  }
  // The board: a spec string, then single fields on top.
  if (!o.board.empty()) s.board = board::parse_board_spec(o.board);
  if (!o.style.empty()) {
    const auto style = board::parse_board_style(o.style);
    if (!style) throw Error("--style '" + o.style + "': expected standard or kalibr");
    s.board.style = *style;
  }
  if (!o.family.empty()) {
    const auto family = board::parse_tag_family(o.family);
    if (!family) throw Error("--family '" + o.family + "': expected tag36h11 or tagStandard41h12");
    s.board.family = *family;
  }
  if (o.rows) s.board.rows = *o.rows;
  if (o.cols) s.board.cols = *o.cols;
  if (o.first_id) s.board.first_id = *o.first_id;
  if (o.tag_size) s.board.tag_size = *o.tag_size;
  if (o.spacing) s.board.spacing = *o.spacing;
  s.coverage = o.coverage;
  if (o.yaw) s.board_yaw = *o.yaw * kDegree;
  if (o.pitch) s.board_pitch = *o.pitch * kDegree;
  if (o.roll) s.board_roll = *o.roll * kDegree;
  if (!o.occlude.empty()) s.occlusion = parse_occlusion(o.occlude);
  // The rails.
  s.rails.track_distance = o.distance;
  s.rails.gauge = o.gauge;
  s.rails.tracks = o.tracks;
  s.rails.track_slopes = o.track_slopes;
  for (const std::string& decoy : o.decoys) s.rails.decoys.push_back(synth::parse_decoy(decoy));
  s.rails.curve_radius = o.curve_radius;
  s.rails.curve_start = o.curve_start;
  if (o.view == "cab") {
    s.view = synth::RailsView::cab();
  } else if (o.view == "pole") {
    s.view = synth::RailsView::pole();
  } else {
    throw Error("--view '" + o.view + "': expected cab or pole");
  }
  if (s.scene == synth::SceneKind::rails) {
    if (o.yaw) s.view.yaw = *o.yaw * kDegree;
    if (o.pitch) s.view.pitch = *o.pitch * kDegree;
    if (o.roll) s.view.roll = *o.roll * kDegree;
  }
  if (o.height) s.view.height = *o.height;
  if (o.lateral) s.view.lateral = *o.lateral;
  s.effects = o.effects;
  set_with_angle(o.motion_blur, s.effects.motion_blur_length, s.effects.motion_blur_angle);
  set_with_angle(o.light_ramp, s.effects.light_ramp, s.effects.light_ramp_angle);
  s.render.supersampling = o.supersampling;
  s.render.colour = o.colour;
  s.motion = o.motion || o.frames > 1;
  s.fps = o.fps;
  s.speed = o.speed;
  s.shutter = o.shutter;
  s.validate();
  return s;
}

int run_synth(const SynthOptions& o) {
  const synth::SynthSettings settings = settings_from(o);
  std::optional<image::PixelFormat> format;
  if (!o.format.empty()) {
    format = image::parse_pixel_format(o.format);
    if (!format) throw Error("--format '" + o.format + "': expected one of " + image::format_names());
  }
  synth::FrameWriter writer(o.output, o.frames, settings.camera.width, settings.camera.height, settings.render.colour,
                            settings.fps, format);
  Progress progress;
  for (int i = 0; i < o.frames; ++i) {
    writer.write(synth::render_frame(settings, i));
    progress.update([&] { return "synth: frame " + std::to_string(i + 1) + "/" + std::to_string(o.frames); });
  }
  progress.end();
  writer.close();
  if (o.json) {
    print_json_line({{"scene", o.scene}, {"frames", o.frames}, {"files", writer.files()}});
  } else {
    for (const auto& file : writer.files()) std::cout << "wrote " << file << '\n';
  }
  return 0;
}

const CommandRegistration registration{
    "synth", "Render synthetic board or rails images with exact ground truth (JSON beside each output)",
    [](CLI::App& app) {
      auto o = std::make_shared<SynthOptions>();
      app.add_option("scene", o->scene, "board or rails")->required()->check(CLI::IsMember({"board", "rails"}));
      app.add_option("-o,--output", o->output, "output: image (.png, .jpg), video (.avi, .mp4, .mkv) or raw frames (.raw)")
          ->required();
      app.add_option("--size", o->size, "image size WxH")->capture_default_str();
      app.add_option("--c", o->c, "adjusted focal length c in half sensor diagonals (Sec. 3.2)")->capture_default_str();
      app.add_option("--alpha", o->alpha, "division lens: distortion parameter alpha (Eq. 3)");
      app.add_option("--brown", o->brown, "Brown lens K1 K2 (model-mismatch tests)")->expected(2)->delimiter(',');
      app.add_option("--iterated", o->iterated, "iterated division lens A1 A2 (Eq. 34)")->expected(2)->delimiter(',');
      app.add_option("--center-offset", o->offset, "distortion center offset DX DY in pixels")->expected(2)->delimiter(',');
      app.add_option("--board", o->board, "board spec tags|kalibr:ROWSxCOLS:TAGSIZE:SPACING[:FAMILY[:FIRSTID]]");
      app.add_option("--style", o->style, "board style: standard or kalibr");
      app.add_option("--rows", o->rows, "board rows");
      app.add_option("--cols", o->cols, "board columns");
      app.add_option("--tag-size", o->tag_size, "tag size in metres");
      app.add_option("--spacing", o->spacing, "gap between tags / tag size");
      app.add_option("--family", o->family, "tag family: tag36h11 or tagStandard41h12");
      app.add_option("--first-id", o->first_id, "id of the bottom-left tag");
      app.add_option("--coverage", o->coverage, "board: share of the image height the sheet fills")->capture_default_str();
      app.add_option("--yaw", o->yaw, "degrees: the board's turn, or the rails camera's");
      app.add_option("--pitch", o->pitch, "degrees: the board's tilt, or the rails camera's (down)");
      app.add_option("--roll", o->roll, "degrees");
      auto* distance =
          app.add_option("--distance", o->distance, "rails: track distance d in metres (two tracks, x = 0 and d)")
              ->capture_default_str();
      app.add_option("--tracks", o->tracks,
                     "rails: X1,X2,...: 1 to 8 track centers in metres, left to right, the sleepers apart "
                     "(instead of --distance; the camera stands at --lateral, default 0)")
          ->delimiter(',')
          ->excludes(distance);
      app.add_option("--track-slopes", o->track_slopes,
                     "rails: S1,S2,...: per track (two without --tracks), dx/dy of its center line, which crosses "
                     "y = 0 at its x: tracks that converge or diverge (points, a crossover); |S| <= 0.1, straight "
                     "tracks without decoys")
          ->delimiter(',');
      app.add_option("--decoy", o->decoys,
                     "rails: KIND:X, repeatable: a line along the tracks that is not a rail at x = X metres: "
                     "kerb (a low bright kerb centered on X), platform (a 0.9 m block with a bright edge strip, its "
                     "edge at X), embankment (dark grass from X); platform and grass lie beyond X, away from x = 0");
      app.add_option("--curve-radius", o->curve_radius,
                     "rails: R metres: beyond --curve-start every track follows a circle about one center, the "
                     "track at x = 0 one of radius |R| (> 0: bends right; 0: straight)")
          ->capture_default_str();
      app.add_option("--curve-start", o->curve_start, "rails: Y metres: where the curve starts along the tracks")
          ->capture_default_str();
      app.add_option("--gauge", o->gauge, "rails: gauge g between rail-head center lines")->capture_default_str();
      app.add_option("--view", o->view, "rails: cab or pole")->capture_default_str();
      app.add_option("--height", o->height, "rails: camera height in metres");
      app.add_option("--lateral", o->lateral, "rails: camera x across the tracks in metres");
      app.add_option("--occlude", o->occlude,
                     "board: FRACTION[,SIDE]: a hand or arm reaching in from SIDE (left, right, top, bottom; "
                     "default left) covers this share of the tags in the image");
      app.add_option("--noise", o->effects.noise_sigma, "Gaussian noise sigma in (8-bit) grey levels");
      app.add_option("--blur", o->effects.blur_sigma, "Gaussian blur sigma in pixels");
      app.add_option("--motion-blur", o->motion_blur,
                     "L[,DEGREES]: linear motion blur along L pixels at this angle (0: to the right, 90: down)")
          ->expected(1, 2)
          ->delimiter(',');
      app.add_option("--light-ramp", o->light_ramp,
                     "R[,DEGREES]: uneven light, brightest side R times the darkest, growing towards this angle "
                     "(0: right, 90: down)")
          ->expected(1, 2)
          ->delimiter(',');
      app.add_option("--vignetting", o->effects.vignetting, "fall-off at the image corners (0..1)");
      app.add_option("--bit-depth", o->effects.bit_depth,
                     "8; 12: 16-bit PNG of 12-bit samples x 16 (machine-vision style); 16: full-range 16-bit PNG")
          ->capture_default_str();
      app.add_option("--jpeg-quality", o->effects.jpeg_quality, "JPEG round trip at this quality (0: none), 8 bits");
      app.add_option("--exposure", o->effects.exposure, "gain")->capture_default_str();
      app.add_option("--seed", o->effects.seed, "noise seed")->capture_default_str();
      app.add_option("--supersampling", o->supersampling, "N: N x N samples per pixel")->capture_default_str();
      app.add_flag("--colour,--color", o->colour, "BGR output instead of grey");
      app.add_option("--format", o->format, "pixel format the frames pass through: " + image::format_names() + " (raw output: required)");
      app.add_option("--frames", o->frames, "number of frames (a motion sequence when > 1)")->capture_default_str();
      app.add_option("--fps", o->fps, "frames per second of the sequence")->capture_default_str();
      app.add_option("--speed", o->speed, "rails: driving speed in m/s")->capture_default_str();
      app.add_option("--shutter", o->shutter,
                     "rails: SECONDS in [0, 0.1] the shutter is open: each frame blurs along the track over --speed "
                     "x SECONDS of the drive (also for one frame)")
          ->capture_default_str();
      app.add_flag("--motion", o->motion, "apply the sequence's motion even for one frame (not --motion-blur)");
      app.add_flag("--json", o->json, "print a JSON summary line");
      return [o] { return run_synth(*o); };
    }};

}  // namespace
}  // namespace divcam::cli
