// Calibration on real photographs nobody here made (../shared/data/real, README there):
// the D435i's 30 poor JPEG views of an aprilgrid and the TUM-VI fisheye's six 16-bit
// views. Tags against OpenCV's aruco on the same images; lines per view; the sigma of
// alpha against the disagreement of disjoint halves of the views.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>
#include <opencv2/aruco.hpp>
#include <opencv2/imgcodecs.hpp>

#include "divcam/board/board_files.hpp"
#include "divcam/calib/board_calibrator.hpp"
#include "divcam/calib/opencv_reference.hpp"
#include "divcam/core/error.hpp"

namespace divcam::calib {
namespace {

namespace fs = std::filesystem;

const fs::path kReal = DIVCAM_REAL_DATA_DIR;

// The folder's images in name order, or none when the real data is not beside this
// checkout (the tests then skip, saying so).
std::vector<fs::path> images(const std::string& folder, const std::string& extension) {
  std::vector<fs::path> out;
  if (!fs::is_directory(kReal / folder)) return out;
  for (const auto& entry : fs::directory_iterator(kReal / folder))
    if (entry.path().extension() == extension) out.push_back(entry.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::string missing(const std::string& folder) {
  return (kReal / folder).string() + " is not there (configure with -DDIVCAM_REAL_DATA_DIR=...)";
}

cv::Mat grey(const fs::path& path) {
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  if (image.empty()) ADD_FAILURE() << "cannot read " << path;
  return image;
}

// The board's tags that OpenCV's aruco finds (Kalibr's 2-cell border).
int aruco_tags(const cv::Mat& image, const board::BoardSpec& spec) {
  const auto dictionary = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11);
  const auto parameters = cv::aruco::DetectorParameters::create();
  parameters->markerBorderBits = 2;
  std::vector<int> ids;
  std::vector<std::vector<cv::Point2f>> corners;
  cv::aruco::detectMarkers(image, dictionary, corners, ids, parameters);
  return static_cast<int>(std::count_if(ids.begin(), ids.end(), [&](int id) {
    return id >= spec.first_id && id < spec.first_id + spec.rows * spec.cols;
  }));
}

struct Calibrated {
  BoardCalibration result;
  std::vector<FrameObservation> frames;
};

Calibrated calibrate(const std::vector<fs::path>& views, const board::BoardSpec& spec) {
  BoardCalibrator calibrator(spec);
  for (const auto& view : views) calibrator.add_frame(grey(view));
  return {calibrator.solve(), calibrator.frames()};
}

TEST(RealBoards, FindAtLeastTheTagsArucoFinds) {
  const auto d435i = images("d435i_aprilgrid", ".jpg");
  const auto tumvi = images("tumvi_fisheye_aprilgrid", ".png");
  if (d435i.empty() || tumvi.empty()) GTEST_SKIP() << missing("");
  const board::BoardSpec spec = board::load_board((kReal / "d435i_aprilgrid" / "target.yaml").string());
  const TagDetector detector(spec);
  int ours = 0;
  int theirs = 0;
  for (const auto& files : {d435i, tumvi})
    for (const auto& file : files) {
      const cv::Mat image = grey(file);
      const int found = static_cast<int>(detector.detect(image).size());
      const int reference = aruco_tags(image, spec);
      EXPECT_GE(found, reference) << file;
      ours += found;
      theirs += reference;
    }
  EXPECT_GT(ours, 2 * theirs);
}

// The 30 photographed views: tags in 25 or more of them, lines from 20 or more, and the
// alphas of the odd- and even-numbered views within 3 combined sigmas.
TEST(RealBoards, D435iViewsGiveOneAlphaWhoseSigmaIsHonest) {
  const auto views = images("d435i_aprilgrid", ".jpg");
  if (views.empty()) GTEST_SKIP() << missing("d435i_aprilgrid");
  ASSERT_EQ(views.size(), 30u);
  const board::BoardSpec spec = board::load_board((kReal / "d435i_aprilgrid" / "target.yaml").string());
  const Calibrated all = calibrate(views, spec);
  const auto with_tags = std::count_if(all.frames.begin(), all.frames.end(), [](const auto& f) { return !f.tags.empty(); });
  EXPECT_GE(with_tags, 25);
  EXPECT_GE(all.result.calibration.frames, 20);
  std::vector<fs::path> odd, even;
  for (std::size_t i = 0; i < views.size(); ++i) (i % 2 ? even : odd).push_back(views[i]);
  const Calibration a = calibrate(odd, spec).result.calibration;
  const Calibration b = calibrate(even, spec).result.calibration;
  const double combined = std::hypot(a.alpha_sigma, b.alpha_sigma);
  EXPECT_LT(std::abs(a.alpha - b.alpha), 3.0 * combined) << a.alpha << " +- " << a.alpha_sigma << " vs " << b.alpha << " +- " << b.alpha_sigma;
  // A mild lens (OpenCV fits fx about 606 px on these views): small positive alpha.
  EXPECT_GT(all.result.calibration.alpha, 0.0);
  EXPECT_LT(all.result.calibration.alpha, 0.08);
  EXPECT_LT(all.result.after.rms_px, all.result.before.rms_px);
}

// The 195-degree fisheye: every view gives its board's lines (most of the 24), and the
// division model straightens them by far; but the views' own alphas disagree (-1.22 to
// -1.62: the model cannot describe this lens everywhere), and the sigma says so rather than
// claiming the joint alpha to 0.001.
TEST(RealBoards, TumViFisheyeGivesEveryViewsLinesAndAnHonestMismatch) {
  const auto views = images("tumvi_fisheye_aprilgrid", ".png");
  if (views.empty()) GTEST_SKIP() << missing("tumvi_fisheye_aprilgrid");
  const board::BoardSpec spec = board::parse_board_spec("kalibr:6x6:0.088:0.3");
  BoardCalibrator calibrator(spec, {.max_alpha_sigma = 10.0});
  for (const auto& view : views) calibrator.add_frame(grey(view));
  for (const auto& frame : calibrator.frames()) {
    EXPECT_GE(frame.tags.size(), 24u) << views[static_cast<std::size_t>(frame.index)];
    EXPECT_GE(frame.lines.size(), 20u) << views[static_cast<std::size_t>(frame.index)];
    EXPECT_TRUE(frame.kept);
  }
  const BoardCalibration result = calibrator.solve();
  EXPECT_LT(result.calibration.alpha, -1.0);
  EXPECT_LT(result.after.rms_px, 0.2 * result.before.rms_px);
  EXPECT_GT(result.frames_alpha_sigma, 0.02);  // the views' alphas spread over 0.4
  EXPECT_EQ(result.calibration.alpha_sigma, result.frames_alpha_sigma);
  // Next to the dataset's own equidistant calibration on the same edge points: straighter
  // everywhere, by most near the center (where the one-parameter model is worst relative).
  const FisheyeCamera published = load_fisheye_camchain((kReal / "tumvi_fisheye_aprilgrid" / "published_calibration.yaml").string());
  const ReferenceStraightness reference = fisheye_straightness(published, result);
  EXPECT_LT(reference.overall.rms_px, result.after.rms_px);
  ASSERT_EQ(reference.bands.size(), 3u);
  for (const auto& band : reference.bands) {
    EXPECT_GT(band.points, 1000);
    EXPECT_LT(band.reference_rms_px, band.division_rms_px) << band.from;
  }
  // The default refusal names the disagreement.
  BoardCalibrator strict(spec);
  for (const auto& view : views) strict.add_frame(grey(view));
  try {
    strict.solve();
    ADD_FAILURE() << "a confident alpha for a lens the model does not fit";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the frames disagree"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace divcam::calib

namespace divcam::calib {
namespace {

TEST(FisheyeCamchain, ReadsKalibrsEquidistantCameraAndRefusesOthers) {
  const fs::path dir = fs::temp_directory_path() / ("divcam-camchain-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const std::string good = write("good.yaml",
                                 "cam0:\n  camera_model: pinhole\n  distortion_model: equidistant\n"
                                 "  intrinsics: [380.8, 380.9, 510.3, 514.3]\n"
                                 "  distortion_coeffs: [0.01, -0.01, 0.006, -0.0017]\n  resolution: [1024, 1024]\n");
  const FisheyeCamera cam = load_fisheye_camchain(good);
  EXPECT_DOUBLE_EQ(cam.fx, 380.8);
  EXPECT_DOUBLE_EQ(cam.cy, 514.3);
  EXPECT_DOUBLE_EQ(cam.k[3], -0.0017);
  EXPECT_EQ(cam.width, 1024);
  const auto refuses = [&](const std::string& path, const std::string& camera, const std::string& fragment) {
    try {
      load_fisheye_camchain(path, camera);
      ADD_FAILURE() << "no error for " << path;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  refuses(good, "cam1", "no camera 'cam1'");
  refuses(write("radtan.yaml", "cam0:\n  camera_model: pinhole\n  distortion_model: radtan\n"), "cam0",
          "only pinhole with equidistant");
  refuses(write("short.yaml", "cam0:\n  camera_model: pinhole\n  distortion_model: equidistant\n"
                              "  intrinsics: [1, 2, 3]\n"),
          "cam0", "intrinsics must be a list of 4 numbers");
  refuses((dir / "absent.yaml").string(), "cam0", "not a readable YAML file");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace divcam::calib
