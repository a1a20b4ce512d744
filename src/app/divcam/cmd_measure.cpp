// `divcam measure`: the distance between two parallel tracks, measured on the distorted
// frames of INPUT (paper, Sec. 4.9-4.11, Eq. 28).
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <string_view>
#include <utility>

#include "command.hpp"
#include "divcam/calib/calibration_file.hpp"
#include "divcam/calib/lens.hpp"
#include "divcam/capture/frame_source.hpp"
#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"
#include "divcam/image/decode.hpp"
#include "divcam/rails/alpha_estimate.hpp"
#include "divcam/rails/measurement_json.hpp"
#include "divcam/rails/overlay.hpp"
#include "divcam/rails/rail_meter.hpp"
#include "measure_recording.hpp"
#include "output.hpp"

namespace divcam::cli {
namespace {

struct MeasureOptions {
  std::string input;
  std::optional<double> alpha;
  std::string calib;
  bool estimate_alpha = false;
  // The meter's options the command line sets directly, at their defaults; the polarity,
  // the pair and the hints are parsed into it from the text below.
  rails::RailMeterOptions meter;
  bool json = false;
  std::string overlay;
  std::string record;
  std::string polarity{rails::name(meter.ridges.polarity)};
  std::vector<std::string> regions;
  std::vector<std::string> rails;
  std::string pair{rails::name(meter.pair)};
  std::size_t learn_frames = 24;
  std::size_t json_points = 200;
  std::uint64_t max_frames = 0;
};

// INPUT as frames: an image file directly, anything else (video, recording, device,
// synth:) through capture::open_source.
class Frames {
 public:
  Frames(const std::string& input, std::uint64_t max_frames) {
    if (std::filesystem::is_regular_file(input) && cv::haveImageReader(input))
      image_ = image::read_image(input, cv::IMREAD_GRAYSCALE);  // throws when refused or corrupt
    if (image_.empty()) source_ = capture::open_source(input, {.max_frames = max_frames});
  }
  // The next grey frame with its capture time; false at the end of the input.
  bool next(cv::Mat& grey, std::int64_t& t_ns) {
    if (!source_) {
      if (done_) return false;
      done_ = true;
      grey = image_;
      t_ns = 0;
      return true;
    }
    for (;;) {
      const auto status = source_->read(frame_, std::chrono::milliseconds(2000));
      if (status == capture::ReadStatus::end_of_stream) return false;
      if (status == capture::ReadStatus::frame) break;
    }
    image::to_grey(frame_.view(), grey);
    t_ns = frame_.info.timestamp_ns;
    return true;
  }

 private:
  cv::Mat image_;
  std::unique_ptr<capture::FrameSource> source_;
  image::Frame frame_;
  bool done_ = false;
};

std::vector<double> parse_numbers(const std::string& text, char separator, const std::string& what) {
  std::vector<double> numbers;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, separator)) {
    try {
      std::size_t used = 0;
      numbers.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw Error(what + ": '" + item + "' in '" + text + "' is not a number");
    }
  }
  return numbers;
}

// "X,Y,W,H" in pixels.
cv::Rect parse_region(const std::string& text) {
  const auto v = parse_numbers(text, ',', "--region");
  if (v.size() != 4 || v[2] <= 0 || v[3] <= 0)
    throw Error("--region takes X,Y,W,H in pixels with W, H > 0, got '" + text + "'");
  return {cvRound(v[0]), cvRound(v[1]), cvRound(v[2]), cvRound(v[3])};
}

// "U,V[;U,V...]": pixel positions one rail passes near.
rails::RailHint parse_rail_hint(const std::string& text) {
  rails::RailHint hint;
  std::stringstream stream(text);
  std::string pair;
  while (std::getline(stream, pair, ';')) {
    const auto v = parse_numbers(pair, ',', "--rail");
    if (v.size() != 2) throw Error("--rail takes U,V[;U,V...] pixel positions, got '" + text + "'");
    hint.points.emplace_back(v[0], v[1]);
  }
  if (hint.points.empty()) throw Error("--rail needs at least one U,V position");
  return hint;
}

// "'a', 'b' or 'c'".
template <std::size_t N>
std::string one_of(const std::array<std::string_view, N>& names) {
  std::string out;
  for (std::size_t i = 0; i < N; ++i)
    out += (i == 0 ? "" : i + 1 == N ? " or " : ", ") + ("'" + std::string(names[i]) + "'");
  return out;
}

double alpha_of(const MeasureOptions& o, int width, int height, model::Vec2& center_px) {
  if (o.alpha) return *o.alpha;
  if (o.estimate_alpha) return 0.0;  // estimated once the options are set
  const calib::Calibration c = calib::read_calibration(o.calib);
  // The rail meter takes the division model (Eq. 28): alpha, the best one-parameter fit of
  // any file, about the lens's center.
  center_px = calib::lens_of(c, width, height, o.calib + " (input " + o.input + ")").normalization.center_offset_px();
  return c.alpha;
}

// The frames the lens and the camera's roll are learnt from: `count` to twice as many,
// evenly spread (consecutive frames would repeat one view). From a file, over all of it
// (every kLearnStride-th frame, the stride doubled whenever twice `count` are kept); from
// a live source, every kLearnStride-th of its first frames.
constexpr std::uint64_t kLearnStride = 10;

std::vector<cv::Mat> learning_frames(Frames& frames, cv::Mat& grey, std::int64_t& t_ns, std::size_t count,
                                     bool whole) {
  std::vector<cv::Mat> kept{grey.clone()};
  std::uint64_t stride = kLearnStride;
  for (std::uint64_t index = 1; (whole || kept.size() < count) && frames.next(grey, t_ns); ++index) {
    if (index % stride != 0) continue;
    kept.push_back(grey.clone());
    if (kept.size() >= 2 * count && count > 0) {
      for (std::size_t k = 0; 2 * k < kept.size(); ++k) kept[k] = kept[2 * k];
      kept.resize((kept.size() + 1) / 2);
      stride *= 2;
    }
  }
  return kept;
}

// rails::check_options names the meter's options as divcamd's [rails] keys; here they are
// this command's flags, in the option and wherever its message names one.
std::string with_flag_names(const rails::OptionProblem& problem) {
  static constexpr std::pair<std::string_view, std::string_view> kFlags[] = {
      {"gauge_m", "--gauge"},           {"min_distance_m", "--min-distance"}, {"max_distance_m", "--max-distance"},
      {"max_roll_deg", "--max-roll"},   {"max_sigma_m", "--max-sigma"},       {"roll_deg", "--roll"},
      {"track_width", "--track-width"}, {"sleeper_period_u", "--sleeper-period"}, {"rails", "--rail"}};
  const auto is_name = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  std::string option = problem.option, message = problem.message;
  for (const auto& [key, flag] : kFlags) {
    if (option == key) option = flag;
    if (key.find('_') == std::string_view::npos) continue;  // a plain word ("rails") is prose in a message
    for (std::size_t at = 0; (at = message.find(key, at)) != std::string::npos;) {
      const std::size_t end = at + key.size();
      if ((at == 0 || !is_name(message[at - 1])) && (end == message.size() || !is_name(message[end]))) {
        message.replace(at, key.size(), flag);
        at += flag.size();
      } else {
        at = end;
      }
    }
  }
  return option + " " + message;
}

int run_measure(const MeasureOptions& o) {
  if (int(o.alpha.has_value()) + int(!o.calib.empty()) + int(o.estimate_alpha) != 1)
    throw Error("give exactly one of --alpha A, --calib FILE and --estimate-alpha");
  // Before any frame is read: learning the roll would replace a --track-width given without --roll.
  if (const auto problem = rails::check_options(o.meter)) throw Error(with_flag_names(*problem));
  auto frames = std::make_unique<Frames>(o.input, o.max_frames);
  cv::Mat grey;
  std::int64_t t_ns = 0;
  if (!frames->next(grey, t_ns)) throw Error("'" + o.input + "' holds no frame");

  rails::RailMeterOptions options = o.meter;
  if (const auto polarity = rails::parse_polarity(o.polarity))
    options.ridges.polarity = *polarity;
  else
    throw Error("--polarity is " + one_of(rails::kPolarityNames) + ", got '" + o.polarity + "'");
  if (const auto pair = rails::parse_pair_choice(o.pair))
    options.pair = *pair;
  else
    throw Error("--pair is " + one_of(rails::kPairChoiceNames) + ", got '" + o.pair + "'");
  for (const std::string& region : o.regions) options.regions.push_back(parse_region(region));
  for (const std::string& rail : o.rails) options.rails.push_back(parse_rail_hint(rail));

  model::Vec2 center_px = model::Vec2::Zero();
  double alpha = alpha_of(o, grey.cols, grey.rows, center_px);
  const model::Normalization normalization(grey.cols, grey.rows, center_px);

  // The lens and the roll, learnt once from frames spread over the input (a file's whole
  // length, a live source's first frames). A file is then measured from its first frame;
  // a live source goes on from where it is.
  const bool learn_roll = !options.roll_deg && o.rails.empty() && o.learn_frames > 1;
  std::optional<rails::AlphaEstimate> estimate;
  if (o.estimate_alpha || learn_roll) {
    const bool file = std::filesystem::exists(o.input);
    const std::vector<cv::Mat> learning =
        learning_frames(*frames, grey, t_ns, std::max<std::size_t>(o.learn_frames, 1), file);
    if (o.estimate_alpha) {
      rails::AlphaEstimateOptions estimation;
      estimation.meter = options;
      estimate = rails::estimate_alpha(learning, normalization, estimation);
      alpha = estimate->alpha;
      if (!o.json)
        std::printf("alpha estimated: %.4f +- %.4f from %d frames of %zu (%d straight lines, %zu points, %.2f px rms)\n",
                    alpha, estimate->sigma, estimate->frames, learning.size(), estimate->lines, estimate->points,
                    estimate->rms_px);
    }
    if (learn_roll && learning.size() > 1) {
      const rails::LearntLayout learnt = rails::learn_layout(learning, normalization, alpha, options);
      options.roll_deg = learnt.roll_deg;
      options.track_width = learnt.track_width;
      if (!options.sleeper_period_u) options.sleeper_period_u = learnt.sleeper_period_u;
      if (!o.json) {
        if (options.roll_deg)
          std::printf("camera roll learnt: %.2f deg, its track's width %.4f, its sleeper period %.4f, from %zu frames\n",
                      *options.roll_deg, options.track_width.value_or(0.0), options.sleeper_period_u.value_or(0.0),
                      learning.size());
        else
          std::printf("camera roll: fewer than 3 of %zu frames show two tracks; learnt from the stream\n",
                      learning.size());
      }
    }
    // The learning read all of a file, even when it kept only the first frame.
    if (file) {
      frames = std::make_unique<Frames>(o.input, o.max_frames);
      frames->next(grey, t_ns);
    } else if (learning.size() > 1 && !frames->next(grey, t_ns)) {
      return 0;
    }
  }
  rails::RailMeter meter(normalization, alpha, options);
  rails::Measurement m;
  cv::Mat last;
  // --overlay: a video of every frame's overlay, or a PNG of the last.
  const std::string extension = std::filesystem::path(o.overlay).extension().string();
  const bool overlay_video = extension == ".mp4" || extension == ".avi" || extension == ".mkv";
  cv::VideoWriter video;
  cv::Mat first_overlay;
  const std::int64_t first_t_ns = t_ns;
  auto open_video = [&](double fps) {
    if (!video.open(o.overlay, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), std::clamp(fps, 1.0, 240.0),
                    first_overlay.size()))
      throw Error("cannot write the overlay video '" + o.overlay + "' (OpenCV has no encoder for it)");
    video.write(first_overlay);
  };
  std::optional<MeasureRecording> recording;
  if (!o.record.empty()) recording.emplace(o.record);
  std::uint64_t frame = 0;
  // A frame that fails to decode ends the run; the recording keeps what came before it.
  try {
    do {
      meter.measure(grey, m);
      // An estimated alpha's uncertainty, carried into sigma_d.
      std::optional<double> alpha_part;
      if (estimate && (alpha_part = rails::distance_sigma_from_alpha(m, normalization, alpha, estimate->sigma,
                                                                      options.selection.gauge_m)))
        m.sigma_m = std::hypot(m.sigma_m, *alpha_part);
      if (recording) recording->write(grey, frame, t_ns, m);
      if (o.json) {
        nlohmann::json line = rails::to_json(m, frame, t_ns, o.json_points);
        line["alpha"] = alpha;
        line["alpha_sigma"] = estimate ? nlohmann::json(estimate->sigma) : nlohmann::json(nullptr);
        line["sigma_from_alpha_m"] = alpha_part ? nlohmann::json(*alpha_part) : nlohmann::json(nullptr);
        line["roll_deg"] = options.roll_deg ? nlohmann::json(*options.roll_deg) : nlohmann::json(nullptr);
        line["track_width"] = options.track_width ? nlohmann::json(*options.track_width) : nlohmann::json(nullptr);
        line["sleeper_period_u"] =
            options.sleeper_period_u ? nlohmann::json(*options.sleeper_period_u) : nlohmann::json(nullptr);
        print_json_line(line);
      } else if (m.ok) {
        std::printf("frame %llu: track distance %.4f m +- %.4f m (q = %.5f, filtered %.4f m)\n",
                    static_cast<unsigned long long>(frame), m.distance_m, m.sigma_m, m.q, m.filtered_distance_m.value_or(0.0));
      } else {
        std::printf("frame %llu: no distance: %s\n", static_cast<unsigned long long>(frame),
                    rails::flag_text(m.flags).c_str());
      }
      if (overlay_video) {
        // Opened at the second frame, at the rate of the first two frames' times.
        cv::Mat picture = rails::draw_overlay(grey, m, normalization, alpha);
        if (frame == 0) {
          first_overlay = std::move(picture);
        } else {
          if (frame == 1) open_video(t_ns > first_t_ns ? 1e9 / static_cast<double>(t_ns - first_t_ns) : 25.0);
          video.write(picture);
        }
      } else {
        last = grey.clone();
      }
      ++frame;
    } while ((o.max_frames == 0 || frame < o.max_frames) && frames->next(grey, t_ns));
  } catch (const std::exception&) {
    if (recording) {
      try {
        recording->close();
      } catch (const std::exception&) {
      }  // the frame's failure is the one to report
    }
    throw;
  }
  if (recording) recording->close();
  if (overlay_video && frame == 1) open_video(25.0);
  if (!o.overlay.empty() && !overlay_video && !cv::imwrite(o.overlay, rails::draw_overlay(last, m, normalization, alpha)))
    throw Error("cannot write the overlay to '" + o.overlay + "'");
  return 0;
}

const CommandRegistration registration{
    "measure", "Measure the distance between two parallel tracks on distorted frames (Eq. 28)",
    [](CLI::App& app) {
      auto o = std::make_shared<MeasureOptions>();
      app.add_option("INPUT", o->input,
                     "distorted frames with two parallel tracks: an image, video, recording, "
                     "v4l2:/dev/videoN, libcamera:ID or synth:rails")->required();
      app.add_option("--alpha", o->alpha, "distortion parameter alpha (Eq. 3)");
      app.add_option("--calib", o->calib, "calibration file (TOML) that holds alpha");
      app.add_flag("--estimate-alpha", o->estimate_alpha,
                   "no calibration: estimate alpha from the straight lines (rails, sleepers) of the first frames");
      app.add_option("--gauge", o->meter.selection.gauge_m, "distance between the detected rail features in metres "
                                          "(rail-head center lines: 1.5 for standard gauge)")
          ->capture_default_str();
      app.add_flag("--json", o->json, "one JSON object per frame on stdout");
      app.add_option("--overlay", o->overlay,
                     "write a picture of what was found (the tracks, the measured pair's arcs, d +- sigma or why "
                     "none): a PNG of the last frame, or with .mp4/.avi/.mkv a video of every frame");
      app.add_option("--record", o->record,
                     "an MCAP file of the frames measured (grey) and each frame's measurement on "
                     "/divcam/track_distance (JSON)");
      app.add_option("--polarity", o->polarity, "rail heads brighter ('bright') or darker ('dark') than their surround, or look for both ('either': polished and rusty rails)");
      app.add_option("--region", o->regions, "search only in X,Y,W,H (pixels; repeatable)");
      app.add_option("--rail", o->rails, "approximate rail position U,V[;U,V...] (pixels; give all four)");
      app.add_option("--min-distance", o->meter.selection.min_distance_m, "smallest plausible track distance in metres")
          ->capture_default_str();
      app.add_option("--max-distance", o->meter.selection.max_distance_m, "largest plausible track distance in metres")
          ->capture_default_str();
      app.add_option("--max-roll", o->meter.selection.max_roll_deg,
                     "largest camera roll in degrees: without hints, four rails must have equal gauges on "
                     "a transversal at most this far from the image rows (90: no check)")
          ->capture_default_str();
      app.add_option("--max-sigma", o->meter.max_sigma_m, "report no distance whose sigma exceeds this (metres)")
          ->capture_default_str();
      app.add_option("--roll", o->meter.roll_deg,
                     "the camera's roll in degrees, when known (the tilt of the transversal on which both "
                     "tracks' gauges are equal); otherwise learnt from the first frames");
      app.add_option("--track-width", o->meter.track_width,
                     "with --roll: the width of the camera's track in lateral units (track_width in --json), "
                     "when known; otherwise learnt with the roll");
      app.add_option("--sleeper-period", o->meter.sleeper_period_u,
                     "the sleeper period of the camera's track (sleeper_period_u in --json), when known; "
                     "otherwise learnt with the roll");
      app.add_option("--pair", o->pair,
                     "which neighbour of the camera's track to measure: nearest, left or right")->capture_default_str();
      app.add_option("--learn-frames", o->learn_frames,
                     "learn alpha (--estimate-alpha) and the roll from this many frames (up to twice as many), "
                     "spread over a file, or every 10th of a live source's first (1: the first frame only, no roll)")->capture_default_str();
      app.add_option("--json-points", o->json_points, "at most this many points per rail in --json (0: all)");
      app.add_option("--max-frames", o->max_frames, "stop after this many frames (0: all)");
      return [o] { return run_measure(*o); };
    }};

}  // namespace
}  // namespace divcam::cli
