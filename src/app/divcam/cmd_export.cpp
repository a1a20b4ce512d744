// `divcam export`: a calibration file as ROS, OpenCV and Kalibr read a camera
// (calib/export.hpp): the raw camera with a fitted distortion model and its worst
// residual, or the undistorted output as a pinhole camera.
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include "command.hpp"
#include "divcam/calib/export.hpp"
#include "divcam/core/error.hpp"
#include "export_file.hpp"
#include "output.hpp"

namespace divcam::cli {
namespace {

struct ExportCommandOptions {
  std::string calib;
  std::string format;
  std::string camera = "raw";
  std::string model;
  std::string policy;
  std::optional<double> focal;
  std::string name = "divcam";
  std::string output;
  bool json = false;
};

int run_export(const ExportCommandOptions& o) {
  if (o.json && o.output.empty()) throw Error("--json needs -o FILE: stdout carries the JSON");
  calib::Calibration c = calib::read_calibration(o.calib);
  if (o.focal) c.c = *o.focal;
  calib::ExportOptions options;
  options.format = calib::parse_export_format(o.format);
  options.undistorted = o.camera == "undistorted";
  if (!o.policy.empty()) {
    if (!options.undistorted) throw Error("--policy sets the undistorted output's geometry: give --camera undistorted");
    options.geometry = remap::parse_output_geometry(o.policy);
  }
  if (!o.model.empty()) options.model = calib::parse_distortion_model(o.model);
  options.camera_name = o.name;
  const calib::Export exported = [&] {
    try {
      return calib::export_calibration(c, options);
    } catch (const Error& e) {
      throw Error(o.calib + ": " + e.what() + (c.c > 0 ? "" : "; give it with --focal C"));
    }
  }();
  if (o.output.empty()) {
    std::cout << exported.text << std::flush;
  } else {
    write_export_file(exported.text, o.output);
  }
  std::fprintf(stderr, "%s\n", calib::summary(exported, options.format).c_str());
  if (o.json) print_json_line(export_json(exported, options.format, o.output));
  return 0;
}

const CommandRegistration registration{
    "export", "Write a calibration as a ROS camera_info, an OpenCV FileStorage or a Kalibr camchain YAML",
    [](CLI::App& app) {
      auto o = std::make_shared<ExportCommandOptions>();
      app.add_option("CALIB", o->calib, "calibration file (TOML, from `divcam calibrate`)")->required();
      app.add_option("--format", o->format, "ros (camera_info), opencv (FileStorage) or kalibr (camchain)")
          ->required()
          ->check(CLI::IsMember({"ros", "opencv", "kalibr"}));
      app.add_option("--camera", o->camera,
                     "raw: the camera's own frames, with a distortion model fitted to the lens; undistorted: "
                     "divcam's undistorted output, a pinhole camera without distortion")
          ->capture_default_str()
          ->check(CLI::IsMember({"raw", "undistorted"}));
      app.add_option("--model", o->model,
                     "distortion model: rational_polynomial (default of ros, opencv), plumb_bob (ros, opencv), "
                     "equidistant (default of kalibr; ros) or radtan (kalibr)")
          ->check(CLI::IsMember({"plumb_bob", "rational_polynomial", "radtan", "equidistant"}));
      app.add_option("--policy", o->policy,
                     "the undistorted output's geometry, as divcamd's [undistort] policy: center (default), fit, "
                     "crop or scale:S");
      app.add_option("--focal", o->focal,
                     "adjusted focal length c in half sensor diagonals (Sec. 3.2), for a calibration that could "
                     "not observe it")
          ->check(CLI::PositiveNumber);
      app.add_option("--name", o->name, "camera_name of the ROS file")->capture_default_str();
      app.add_option("-o,--output", o->output, "write the file here (default: stdout)");
      app.add_flag("--json", o->json, "print a JSON summary on stdout (needs -o)");
      return [o] { return run_export(*o); };
    }};

}  // namespace
}  // namespace divcam::cli
