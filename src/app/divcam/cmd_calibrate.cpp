// `divcam calibrate`: alpha (Eq. 3) from the straight edges of an AprilTag board in one
// or more frames (calib/board_calibrator.hpp).
#include <cstdio>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "command.hpp"
#include "divcam/board/board_files.hpp"
#include "divcam/calib/board_calibrator.hpp"
#include "divcam/calib/calibration_file.hpp"
#include "divcam/calib/export.hpp"
#include "divcam/calib/opencv_reference.hpp"
#include "divcam/calib/report.hpp"
#include "divcam/capture/frame_source.hpp"
#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"
#include "export_file.hpp"
#include "output.hpp"

namespace divcam::cli {
namespace {

struct CalibrateOptions {
  std::vector<std::string> inputs;
  std::string board;
  bool center = false;
  std::string model = "division";
  bool json = false;
  std::string output;
  std::string report;
  std::uint64_t max_frames = 200;
  double max_sigma = 0.005;
  double max_edge_width = calib::CalibratorOptions{}.max_edge_width_px;
  int threads = 1;
  bool compare_opencv = false;
  std::string compare_fisheye;
  std::vector<std::string> exports;  // FORMAT:FILE
};

// --export FORMAT:FILE, checked before any frame is read.
struct ExportRequest {
  calib::ExportFormat format;
  std::string path;
};

std::vector<ExportRequest> export_requests(const std::vector<std::string>& specs) {
  std::vector<ExportRequest> requests;
  for (const auto& spec : specs) {
    const auto colon = spec.find(':');
    if (colon == std::string::npos || colon + 1 == spec.size())
      throw Error("--export takes FORMAT:FILE (FORMAT ros, opencv or kalibr), got '" + spec + "'");
    requests.push_back({calib::parse_export_format(spec.substr(0, colon)), spec.substr(colon + 1)});
  }
  return requests;
}

nlohmann::json to_json(const calib::BoardCalibration& r, const std::string& focal_note) {
  const calib::Calibration& c = r.calibration;
  nlohmann::json j{
      {"alpha", c.alpha},
      {"alpha_sigma", c.alpha_sigma},
      {"frames_alpha_sigma", r.frames_alpha_sigma},
      {"c", c.c},
      {"alpha_hat", c.alpha_hat},
      {"center_px", {c.center_px.x(), c.center_px.y()}},
      {"center_sigma_px", {r.fit.center_sigma_px.x(), r.fit.center_sigma_px.y()}},
      {"model", calib::name(c.model)},
      {"lines", c.lines},
      {"points", c.points},
      {"frames", c.frames},
      {"rms_px", c.rms_px},
      {"p95_px", c.p95_px},
      {"rms_before_px", r.before.rms_px},
      {"p95_before_px", r.before.p95_px},
      {"coverage", c.coverage},
      {"width", c.width},
      {"height", c.height},
      {"board", c.board},
  };
  if (c.model == calib::LensModel::iterated2) {
    j["alpha1"] = c.alpha1;
    j["alpha2"] = c.alpha2;
  }
  if (!focal_note.empty()) j["c_note"] = focal_note;
  return j;
}

int run_calibrate(const CalibrateOptions& o) {
  const board::BoardSpec spec = board::load_board(o.board);
  const std::vector<ExportRequest> exports = export_requests(o.exports);
  calib::CalibratorOptions options;
  options.estimate_center = o.center;
  options.iterated = o.model == "iterated2";
  options.max_alpha_sigma = o.max_sigma;
  options.max_edge_width_px = o.max_edge_width;
  options.detector.threads = o.threads;
  calib::BoardCalibrator calibrator(spec, options);

  // The report shows the kept frame with the most edge points.
  cv::Mat report_frame;
  std::size_t report_points = 0;
  int report_index = -1;
  std::vector<calib::ReportView> report_views;  // every kept frame, small
  const auto write_report = [&](const calib::BoardCalibration& result, const std::string& refusal) {
    const cv::Mat picture =
        calib::render_report(report_frame, report_index, result, calibrator.frames(), report_views, refusal);
    if (!cv::imwrite(o.report, picture)) throw Error("cannot write the report image " + o.report);
    std::fprintf(stderr, "wrote %s\n", o.report.c_str());
  };

  capture::SourceOptions source_options;
  source_options.max_frames = o.max_frames;
  image::Frame frame;
  cv::Mat grey;
  for (const auto& input : o.inputs) {
    auto source = capture::open_source(input, source_options);
    int timeouts = 0;
    while (true) {
      const auto status = source->read(frame, std::chrono::milliseconds(2000));
      if (status == capture::ReadStatus::end_of_stream) break;
      if (status == capture::ReadStatus::timeout) {
        if (++timeouts == 3) throw Error(input + ": no frame for 6 s");
        continue;
      }
      timeouts = 0;
      image::to_grey(frame.view(), grey);
      const calib::FrameObservation& seen = calibrator.add_frame(grey);
      std::size_t points = 0;
      for (const auto& line : seen.lines) points += line.points.size();
      const std::string kept =
          seen.kept      ? "kept (+" + std::to_string(seen.new_cells) + " coverage cells" + (seen.new_view ? ", a new view)" : ")")
          : seen.lines.empty() ? "not kept (no board lines)"
          : seen.blurred       ? "not kept (too blurred: edges wider than --max-edge-width)"
                               : "not kept (the view of a kept frame)";
      std::fprintf(stderr,
                   "%s frame %d: %zu tags (%d more in the undistorted view), %zu lines, %zu points, edge width %.2f px, "
                   "alpha %.5f +- %.5f, %s\n",
                   input.c_str(), seen.index, seen.tags.size(), seen.tags_redetected, seen.lines.size(), points,
                   seen.edge_width_px, seen.alpha, seen.alpha_sigma, kept.c_str());
      if (seen.kept && !o.report.empty()) {
        report_views.push_back({seen.index, {}});
        cv::resize(grey, report_views.back().thumbnail, cv::Size(), calib::kViewScale, calib::kViewScale, cv::INTER_AREA);
      }
      if (seen.kept && points > report_points) {
        report_points = points;
        report_index = seen.index;
        report_frame = grey.clone();
      }
    }
  }

  calib::BoardCalibration result;
  try {
    result = calibrator.solve();
  } catch (const Error& refused) {
    // The report shows what was found and why it is not enough, then the error stands.
    if (o.report.empty() || report_index < 0) throw;
    write_report(calibrator.solve(calib::BoardCalibrator::Refusal::never), refused.what());
    throw;
  }
  const calib::Calibration& c = result.calibration;
  if (!o.output.empty()) {
    calib::write_calibration(c, o.output);
    std::fprintf(stderr, "wrote %s\n", o.output.c_str());
  }
  if (!o.report.empty()) write_report(result, "");
  nlohmann::json json = to_json(result, result.focal_note);
  for (const auto& request : exports) {
    // The raw camera in the format's default model, as `divcam export` writes it.
    const calib::Export exported = [&] {
      try {
        calib::ExportOptions options;
        options.format = request.format;
        return calib::export_calibration(c, options);
      } catch (const Error& e) {
        throw Error("--export " + request.path + ": " + e.what());
      }
    }();
    write_export_file(exported.text, request.path);
    std::fprintf(stderr, "wrote %s: %s\n", request.path.c_str(), calib::summary(exported, request.format).c_str());
    json["exports"].push_back(export_json(exported, request.format, request.path));
  }
  if (o.compare_opencv) {
    const auto reference = calib::calibrate_opencv_k1(board::Board(spec), calibrator.frames(), result.lines,
                                                      c.width, c.height);
    if (!reference) {
      std::fprintf(stderr, "OpenCV k1: needs at least 3 kept views of the board\n");
      json["opencv_k1"] = nullptr;
    } else {
      json["opencv_k1"] = {{"k1", reference->k1},
                           {"focal_px", reference->focal_px},
                           {"reprojection_rms_px", reference->reprojection_rms_px},
                           {"views", reference->views},
                           {"rms_px", reference->straightness.rms_px},
                           {"p95_px", reference->straightness.p95_px}};
      if (!o.json) {
        std::printf("OpenCV k1   %.6f (f %.1f px, %d views): straightness rms %.3f px p95 %.3f px\n", reference->k1,
                    reference->focal_px, reference->views, reference->straightness.rms_px,
                    reference->straightness.p95_px);
      }
    }
  }
  std::string fisheye_text;  // printed after the summary
  if (!o.compare_fisheye.empty()) {
    const auto colon = o.compare_fisheye.rfind(':');
    const bool named = colon != std::string::npos && o.compare_fisheye.compare(colon + 1, 3, "cam") == 0;
    const calib::FisheyeCamera camera = calib::load_fisheye_camchain(
        named ? o.compare_fisheye.substr(0, colon) : o.compare_fisheye, named ? o.compare_fisheye.substr(colon + 1) : "cam0");
    const calib::ReferenceStraightness reference = calib::fisheye_straightness(camera, result);
    nlohmann::json bands = nlohmann::json::array();
    for (const auto& b : reference.bands) {
      bands.push_back({{"radius_from", b.from}, {"radius_to", b.to}, {"points", b.points},
                       {"division_rms_px", b.division_rms_px}, {"fisheye_rms_px", b.reference_rms_px}});
    }
    json["fisheye_reference"] = {{"rms_px", reference.overall.rms_px}, {"p95_px", reference.overall.p95_px},
                                 {"bands", bands}};
    char text[256];
    std::snprintf(text, sizeof text, "fisheye ref  straightness rms %.3f px p95 %.3f px (%s, on the same edge points)\n",
                  reference.overall.rms_px, reference.overall.p95_px, o.compare_fisheye.c_str());
    fisheye_text = text;
    for (const auto& b : reference.bands) {
      std::snprintf(text, sizeof text, "  |x| %.1f-%.1f: %6d points, %s rms %.3f px, fisheye rms %.3f px\n", b.from,
                    std::min(b.to, 9.9), b.points, calib::name(c.model).data(), b.division_rms_px, b.reference_rms_px);
      fisheye_text += text;
    }
  }
  if (o.json) {
    print_json_line(json);
  } else {
    std::printf("alpha       %.6f +- %.6f\n", c.alpha, c.alpha_sigma);
    if (c.model == calib::LensModel::iterated2) std::printf("alpha1/2    %.6f %.6f (Eq. 34)\n", c.alpha1, c.alpha2);
    if (c.c > 0.0) {
      std::printf("c           %.5f (alpha_hat = alpha c^2 = %.6f)\n", c.c, c.alpha_hat);
    } else {
      std::printf("c           unknown: %s\n", result.focal_note.c_str());
    }
    if (o.center) {
      std::printf("center      %.3f %.3f px (+- %.3f %.3f)\n", c.center_px.x(), c.center_px.y(),
                  result.fit.center_sigma_px.x(), result.fit.center_sigma_px.y());
    } else {
      std::printf("center      %.3f %.3f px (held)\n", c.center_px.x(), c.center_px.y());
    }
    std::printf("lines       %d (%d points, %d frames, coverage %.0f%%)\n", c.lines, c.points, c.frames,
                100.0 * c.coverage);
    std::printf("straightness before rms %.3f px p95 %.3f px, after rms %.3f px p95 %.3f px\n",
                result.before.rms_px, result.before.p95_px, c.rms_px, c.p95_px);
    std::fputs(fisheye_text.c_str(), stdout);
  }
  return 0;
}

const CommandRegistration registration{
    "calibrate", "Calibrate alpha from the straight edges of an AprilTag board",
    [](CLI::App& app) {
      auto o = std::make_shared<CalibrateOptions>();
      app.add_option("INPUT", o->inputs,
                     "images, videos, recordings, globs or live sources (v4l2:/dev/video0, libcamera:0)")
          ->required();
      app.add_option("--board", o->board,
                     "the board: tags:ROWSxCOLS:TAGSIZE:SPACING or kalibr:ROWSxCOLS:TAGSIZE:SPACING "
                     "[:FAMILY[:FIRSTID]], or a Kalibr target .yaml, or a .toml with a [board] table")
          ->required();
      app.add_flag("--center", o->center, "also estimate the distortion center (2 more parameters)");
      app.add_option("--model", o->model, "division (Eq. 3) or iterated2 (Eq. 34, two parameters)")
          ->check(CLI::IsMember({"division", "iterated2"}));
      app.add_flag("--json", o->json, "print one JSON object on stdout");
      app.add_option("-o,--output", o->output, "write the calibration file (TOML)");
      app.add_option("--report", o->report, "write the report picture (PNG)");
      app.add_option("--max-frames", o->max_frames, "read at most this many frames from each input")
          ->check(CLI::PositiveNumber);
      app.add_option("--max-sigma", o->max_sigma, "refuse when the sigma of alpha exceeds this")
          ->check(CLI::PositiveNumber);
      app.add_option("--max-edge-width", o->max_edge_width, "px: frames whose edges are blurred wider are not kept")
          ->capture_default_str()
          ->check(CLI::PositiveNumber);
      app.add_flag("--compare-opencv", o->compare_opencv,
                   "also run cv::calibrateCamera with k1 only on the same tag detections (3+ views) and "
                   "measure its straightness on the same edge points");
      app.add_option("--compare-fisheye", o->compare_fisheye,
                     "also measure the straightness of a published fisheye calibration (Kalibr camchain YAML, "
                     "pinhole + equidistant; FILE or FILE:camN) on the same edge points, per band of image radius");
      app.add_option("--export", o->exports,
                     "also write the calibrated raw camera as FORMAT:FILE, FORMAT ros, opencv or kalibr (as "
                     "`divcam export` with its default model; repeatable)");
      app.add_option("--threads", o->threads, "apriltag detector threads (more than 1 risks apriltag's worker-pool races)")->check(CLI::Range(1, 64));
      return [o] { return run_calibrate(*o); };
    }};

}  // namespace
}  // namespace divcam::cli
