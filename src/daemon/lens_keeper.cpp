#include "lens_keeper.hpp"

#include <spdlog/spdlog.h>

#include <string_view>

#include "divcam/board/board_files.hpp"
#include "divcam/calib/lens.hpp"
#include "divcam/core/error.hpp"
#include "divcam/model/normalization.hpp"

namespace divcam::daemon {
namespace {

// Where the frames undistorted through `lens.map` are in the lens's coordinates.
divcam_shm_geometry geometry_of(const LensState& lens) {
  const remap::UndistortMap& map = *lens.map;
  const model::Normalization source(map.source_width(), map.source_height(), lens.calibration.center_px);
  const model::Vec2 principal = map.principal_point();  // where xi = 0
  divcam_shm_geometry g{};
  g.scale = map.scale();
  g.pixels_per_unit = source.pixels_per_unit() / map.scale();
  g.principal_x = principal.x();
  g.principal_y = principal.y();
  g.focal_c = lens.calibration.c;
  g.source_center_x = source.center_offset_px().x();
  g.source_center_y = source.center_offset_px().y();
  g.source_width = static_cast<std::uint32_t>(map.source_width());
  g.source_height = static_cast<std::uint32_t>(map.source_height());
  return g;
}

// The lens of `calibration` for frames of `width` x `height` (calib::lens_of, which
// refuses a calibration for another size, naming it by `what`).
std::shared_ptr<LensState> make_lens(const calib::Calibration& calibration, int width, int height,
                                     const std::string& policy, bool undistort,
                                     std::string_view what = "the calibration") {
  auto lens = std::make_shared<LensState>();
  lens->calibration = calibration;
  lens->policy = policy;
  calib::Calibration identity = calibration;
  identity.model = calib::LensModel::division;
  identity.alpha = 0.0;
  const calib::Lens l = calib::lens_of(undistort ? calibration : identity, width, height, what);
  lens->map = std::make_shared<const remap::UndistortMap>(l.normalization, l.radial,
                                                          remap::parse_output_geometry(undistort ? policy : "center"));
  lens->geometry = geometry_of(*lens);
  return lens;
}

}  // namespace

LensKeeper::LensKeeper(const Config& config, std::string config_path, Metrics& metrics)
    : config_(config), config_path_(std::move(config_path)), metrics_(metrics), policy_(config.undistort.policy) {}

void LensKeeper::start(const capture::SourceInfo& info) {
  info_ = info;
  if (auto l = configured_lens(config_)) install(std::move(l));
}

// The lens from the configuration (fixed alpha or file); empty when it has to be
// calibrated from the board in view.
std::shared_ptr<LensState> LensKeeper::configured_lens(const Config& c) const {
  const auto& cal = c.calibration;
  const bool undistort = config_.undistort.enabled;  // a restart-only key
  if (cal.alpha)
    return make_lens(calib::division_calibration(*cal.alpha, info_.width, info_.height), info_.width, info_.height,
                     c.undistort.policy, undistort);
  if (!cal.file.empty())
    return make_lens(calib::read_calibration(cal.file), info_.width, info_.height, c.undistort.policy, undistort,
                     "calibration " + cal.file + " (source " + info_.uri + ")");
  if (!cal.board.empty()) return nullptr;
  throw Error("no lens: set [calibration] alpha, file or board in " +
              (config_path_.empty() ? std::string("the config") : config_path_));
}

std::shared_ptr<LensState> LensKeeper::reloaded(const Config& next) const {
  auto lens = configured_lens(next);
  if (!lens && next.undistort.policy != current_policy())
    if (const auto l = current())
      lens = make_lens(l->calibration, l->map->source_width(), l->map->source_height(), next.undistort.policy,
                       config_.undistort.enabled);
  return lens;
}

std::string LensKeeper::current_policy() const {
  std::lock_guard lock(mutex_);
  return policy_;
}

void LensKeeper::apply_reload(std::shared_ptr<LensState> lens, const std::string& policy) {
  {
    std::lock_guard lock(mutex_);
    policy_ = policy;
  }
  if (lens) install(std::move(lens));
}

void LensKeeper::install(std::shared_ptr<LensState> next) {
  next->generation = ++generations_;
  metrics_.alpha = next->alpha();
  spdlog::info("lens: {} alpha = {:.5f} (sigma {:.5f}), LUT {}x{}, {:.2f} bytes/px",
               calib::name(next->calibration.model), next->alpha(), next->calibration.alpha_sigma,
               next->map->width(), next->map->height(), next->map->bytes_per_pixel());
  lens_.store(std::move(next));
}

void LensKeeper::follow_frame_size(int width, int height, bool size_changed) {
  if (size_changed) calibrator_.reset();
  const auto l = current();
  if (l && (l->map->source_width() != width || l->map->source_height() != height))
    install(make_lens(calib::resized(l->calibration, width, height), width, height, l->policy,
                      config_.undistort.enabled));
}

void LensKeeper::calibrate_with(const cv::Mat& frame_grey) {
  if (!calibrator_) {
    calibrator_.emplace(board::load_board(config_.calibration.board));
    spdlog::info("calibrating alpha from the board {} ({} frames)", config_.calibration.board,
                 config_.calibration.frames);
  }
  const calib::FrameObservation& seen = calibrator_->add_frame(frame_grey);
  int kept = 0;
  for (const auto& f : calibrator_->frames()) kept += f.kept ? 1 : 0;
  {
    std::lock_guard lock(mutex_);
    calibration_status_ = "calibrating from the board: " + std::to_string(kept) + "/" +
                          std::to_string(config_.calibration.frames) + " frames";
  }
  const bool board_left = kept > 0 && seen.tags.empty();
  if (kept < config_.calibration.frames && !board_left) return;
  try {
    const calib::BoardCalibration result = calibrator_->solve();
    const auto& c = result.calibration;
    spdlog::info("calibrated: alpha = {:.5f} +- {:.5f} from {} lines in {} frames, rms {:.3f} px", c.alpha,
                 c.alpha_sigma, c.lines, c.frames, c.rms_px);
    install(make_lens(c, frame_grey.cols, frame_grey.rows, current_policy(), config_.undistort.enabled));
    calib::TagDetectorOptions quick;
    quick.threads = 1;
    quick.quad_decimate = 2.0f;  // finding whether any tag is left needs no precision
    quick.thorough = false;
    board_watch_.emplace(board::load_board(config_.calibration.board), quick);
  } catch (const Error& e) {
    spdlog::warn("calibration failed, trying again on the next frames: {}", e.what());
    std::lock_guard lock(mutex_);
    calibration_status_ = std::string("calibration failed: ") + e.what();
  }
  calibrator_.reset();
}

void LensKeeper::board_left() {
  spdlog::info("the calibration board has left the view: measuring the rails");
  board_watch_.reset();
}

}  // namespace divcam::daemon
