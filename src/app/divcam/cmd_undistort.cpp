// `divcam undistort`: writes the undistorted image or video of an input: output
// pixel -> undistorted point -> distorted point (Eq. 6, or Eq. 35 for the iterated
// model) -> source pixel (Eq. 1), through the remap LUT.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>

#include "command.hpp"
#include "progress.hpp"
#include "divcam/calib/calibration_file.hpp"
#include "divcam/calib/lens.hpp"
#include "divcam/capture/frame_source.hpp"
#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"
#include "divcam/remap/remap.hpp"
#include "output.hpp"

namespace divcam::cli {
namespace {

using image::PixelFormat;

struct UndistortOptions {
  std::string input;
  std::string output;
  std::optional<double> alpha;
  std::string calib;
  std::string policy = "center";
  bool nearest = false;
  int threads = 0;
  int fill = 0;
  bool json = false;
};

std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

bool is_image_path(const std::string& path) {
  for (const char* ext : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm", ".webp"})
    if (extension_of(path) == ext) return true;
  return false;
}

// The lens of the options for frames of `width` x `height`, and how --json describes it.
struct Lens {
  calib::Lens lens;
  nlohmann::json description;
};

Lens lens_of(const UndistortOptions& o, int width, int height) {
  if (o.alpha)
    return {calib::lens_of(calib::division_calibration(*o.alpha, width, height), width, height),
            {{"model", "division"}, {"alpha", *o.alpha}}};
  const calib::Calibration c = calib::read_calibration(o.calib);
  nlohmann::json d{{"model", std::string(calib::name(c.model))},
                   {"alpha", c.alpha},
                   {"center_px", {c.center_px.x(), c.center_px.y()}}};
  if (c.model == calib::LensModel::iterated2) {
    d["alpha1"] = c.alpha1;
    d["alpha2"] = c.alpha2;
  }
  return {calib::lens_of(c, width, height, o.calib + " (input " + o.input + ")"), d};
}

// The remap's output for a source format: BGR24 for colour (fused from YUYV), GREY for
// grey; formats without a kernel (MJPEG, UYVY, YUV420) are converted to BGR24 first.
PixelFormat output_format(PixelFormat source) {
  return source == PixelFormat::GREY ? PixelFormat::GREY : PixelFormat::BGR24;
}

class Writer {
 public:
  Writer(std::string path, double fps) : path_(std::move(path)), fps_(fps > 0 ? fps : 30.0) {}

  void write(const cv::Mat& image) {
    ++frames_;
    if (is_image_path(path_)) {
      if (frames_ > 1)
        throw Error("the input has more than one frame, but " + path_ +
                    " is an image; give a video output (.mp4, .avi, .mkv)");
      if (!cv::imwrite(path_, image)) throw Error("cannot write the image " + path_);
      return;
    }
    if (!video_.isOpened()) {
      const std::string ext = extension_of(path_);
      const int fourcc = ext == ".avi" ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G')
                                       : cv::VideoWriter::fourcc('m', 'p', '4', 'v');
      if (ext != ".mp4" && ext != ".avi" && ext != ".mkv" && ext != ".mov")
        throw Error("output " + path_ + ": give an image (.png, .jpg, ...) or a video (.mp4, .avi, .mkv, .mov)");
      video_.open(path_, fourcc, fps_, image.size(), image.channels() == 3);
      if (!video_.isOpened()) throw Error("cannot open the video writer for " + path_);
    }
    video_.write(image);
  }
  int frames() const { return frames_; }

 private:
  std::string path_;
  double fps_;
  int frames_ = 0;
  cv::VideoWriter video_;
};

int run_undistort(const UndistortOptions& o) {
  if (o.alpha.has_value() == !o.calib.empty()) throw Error("give exactly one of --alpha A and --calib FILE");
  if (o.fill < 0 || o.fill > 255) throw Error("--fill must be a grey level 0..255, got " + std::to_string(o.fill));
  if (o.threads < 0) throw Error("--threads must be 0 (all) or positive, got " + std::to_string(o.threads));
  const remap::OutputGeometry geometry = remap::parse_output_geometry(o.policy);
  remap::ThreadPool pool(o.threads);
  const remap::RemapOptions options{o.nearest ? remap::Interpolation::nearest : remap::Interpolation::bilinear,
                                    &pool, static_cast<std::uint8_t>(o.fill)};

  auto source = capture::open_source(o.input);
  Writer writer(o.output, source->info().fps);
  std::unique_ptr<remap::UndistortMap> map;
  nlohmann::json lens_description;
  image::Frame frame, undistorted;
  cv::Mat bgr;
  double build_ms = 0;
  Progress progress;
  for (;;) {
    const auto status = source->read(frame, std::chrono::milliseconds(5000));
    if (status == capture::ReadStatus::end_of_stream) break;
    if (status == capture::ReadStatus::timeout) throw Error("no frame from " + o.input + " within 5 s");
    if (!map || map->source_width() != frame.width() || map->source_height() != frame.height()) {
      const auto start = std::chrono::steady_clock::now();
      Lens lens = lens_of(o, frame.width(), frame.height());
      map = std::make_unique<remap::UndistortMap>(lens.lens.normalization, lens.lens.radial, geometry);
      build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      lens_description = lens.description;
    }
    image::FrameView view = frame.view();
    if (!remap::supported(view.format, output_format(view.format))) {
      image::to_bgr(view, bgr);
      view = {PixelFormat::BGR24, bgr.cols, bgr.rows, bgr.step, {bgr.data, bgr.step * bgr.rows}};
    }
    remap::remap(*map, view, output_format(view.format), undistorted, options);
    writer.write(image::wrap(undistorted.view()));
    progress.update([&] { return "undistort: frame " + std::to_string(writer.frames()); });
  }
  progress.end();
  if (writer.frames() == 0) throw Error(o.input + " holds no frames");

  const double valid = cv::countNonZero(map->validity_mask()) / (double(map->width()) * map->height());
  if (o.json) {
    print_json_line({{"input", o.input},
                     {"output", o.output},
                     {"frames", writer.frames()},
                     {"width", map->width()},
                     {"height", map->height()},
                     {"lens", lens_description},
                     {"policy", remap::to_string(geometry)},
                     {"scale", map->scale()},
                     {"valid_fraction", valid},
                     {"lut_bytes_per_px", map->bytes_per_pixel()},
                     {"lut_build_ms", build_ms}});
  } else {
    std::printf("%s: %d frame(s) %dx%d, policy %s (scale %.6f), %.1f %% valid pixels\n", o.output.c_str(),
                writer.frames(), map->width(), map->height(), remap::to_string(geometry).c_str(), map->scale(),
                100 * valid);
  }
  return 0;
}

const CommandRegistration registration{
    "undistort", "Undistort an image, video or recording (remap LUT of Eq. 6 / Eq. 35)",
    [](CLI::App& app) {
      auto o = std::make_shared<UndistortOptions>();
      app.add_option("INPUT", o->input, "image, video, recording (.mcap) or frames/*.png")->required();
      app.add_option("-o,--output", o->output, "output image (.png, .jpg, ...) or video (.mp4, .avi, .mkv)")
          ->required();
      app.add_option("--alpha", o->alpha, "distortion parameter alpha (Eq. 3)");
      app.add_option("--calib", o->calib, "calibration file (TOML, from `divcam calibrate`)");
      app.add_option("--policy", o->policy,
                     "output geometry: center (scale 1, the paper's choice), fit (every source pixel "
                     "visible), crop (no invalid pixel) or scale:S")
          ->capture_default_str();
      app.add_flag("--nearest", o->nearest, "nearest-neighbour instead of bilinear interpolation");
      app.add_option("--threads", o->threads, "row-band threads (0 = all)")->capture_default_str();
      app.add_option("--fill", o->fill, "grey level of pixels outside the source or the model's domain")
          ->capture_default_str();
      app.add_flag("--json", o->json, "print a JSON summary on stdout");
      return [o] { return run_undistort(*o); };
    }};

}  // namespace
}  // namespace divcam::cli
