// The lens's life in the node: the lens the config gives (a fixed alpha or a calibration
// file), the calibration from the board in view when it gives none, the board watch after
// it, the lens for frames of another size, and what a reload changes. Every lens is built
// off the hot path and published as one immutable LensState, so no frame is undistorted
// with half of two lenses.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "divcam/calib/board_calibrator.hpp"
#include "divcam/calib/calibration_file.hpp"
#include "divcam/calib/tag_detector.hpp"
#include "divcam/capture/frame_source.hpp"
#include "divcam/daemon/config.hpp"
#include "divcam/daemon/metrics.hpp"
#include "divcam/remap/undistort_map.hpp"
#include "divcam/shm_abi.h"

namespace divcam::daemon {

// The lens the processing thread uses for one frame: immutable once published.
struct LensState {
  std::uint64_t generation = 0;    // RailLens::generation
  calib::Calibration calibration;  // the lens (model, alpha, center) for the map's source size
  std::string policy;              // [undistort] policy the map was built for
  // The LUT frames of the map's source size are published through: with [undistort]
  // enabled = false the identity (alpha 0), so the frames go out as they came.
  std::shared_ptr<const remap::UndistortMap> map;
  // Where the frames undistorted through `map` are in the lens's coordinates, as every
  // published frame carries it (shm_abi.h).
  divcam_shm_geometry geometry{};

  double alpha() const { return calibration.alpha; }
};

class LensKeeper {
 public:
  LensKeeper(const Config& config, std::string config_path, Metrics& metrics);

  // The caller's thread, before the pipeline starts: installs the configured lens, if the
  // config gives one. Throws divcam::Error for no lens at all or a bad one.
  void start(const capture::SourceInfo& info);
  // The lens a reloaded config gives ([calibration] alpha or file, read again since the
  // file may have been rewritten; a running lens under a new [undistort] policy), or
  // nullptr to keep the running one. Throws divcam::Error for a bad lens.
  std::shared_ptr<LensState> reloaded(const Config& next) const;
  // Applies a reload: `lens` when given, and `policy` for lenses calibrated from now on.
  void apply_reload(std::shared_ptr<LensState> lens, const std::string& policy);

  // Any thread.
  std::shared_ptr<const LensState> current() const { return lens_.load(); }
  // Calls f with the calibration's progress ("" when none), under the keeper's lock.
  template <class F>
  auto with_calibration_status(F f) const {
    std::lock_guard lock(mutex_);
    return f(calibration_status_);
  }

  // The processing thread.
  // A frame of `width` x `height`: a size change restarts a calibration under way, and
  // the lens is built again for the new size.
  void follow_frame_size(int width, int height, bool size_changed);
  // One frame towards the calibration from the board; installs the lens once enough
  // frames are kept (or the board left the view), then watches for the board to leave.
  void calibrate_with(const cv::Mat& frame_grey);
  // True while the calibration's board may still be in view: `grey` gives the frame when
  // that has to be looked at. The rails wait for it to leave, since the board's evenly
  // spaced edges pass for four rails.
  template <class Grey>
  bool board_in_view(Grey grey) {
    if (board_watch_ && board_watch_->detect(grey()).empty()) board_left();
    return board_watch_.has_value();
  }

 private:
  std::shared_ptr<LensState> configured_lens(const Config& c) const;
  std::string current_policy() const;
  void install(std::shared_ptr<LensState> next);
  void board_left();

  const Config& config_;  // as started
  std::string config_path_;
  Metrics& metrics_;
  capture::SourceInfo info_;

  std::atomic<std::shared_ptr<const LensState>> lens_;
  std::atomic<std::uint64_t> generations_{0};  // install() only

  mutable std::mutex mutex_;  // guards calibration_status_, policy_
  std::string calibration_status_;
  std::string policy_;  // the live [undistort] policy

  std::optional<calib::BoardCalibrator> calibrator_;
  std::optional<calib::TagDetector> board_watch_;
};

}  // namespace divcam::daemon
