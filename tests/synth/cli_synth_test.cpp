// `divcam synth`: the README's example commands write images with truth JSON, and bad
// options fail with a specific message and exit code 1. Runs the built tool; skipped when
// the tool has not been built in this build tree.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "divcam/image/pixel_format.hpp"

namespace {

namespace fs = std::filesystem;

struct CommandResult {
  int status = 0;
  std::string output;  // stdout and stderr
};

CommandResult run(const std::string& arguments) {
  const std::string command = std::string(DIVCAM_BINARY_DIR) + "/bin/divcam " + arguments + " 2>&1";
  CommandResult result;
  FILE* pipe = popen(command.c_str(), "r");
  std::array<char, 512> buffer;
  while (fgets(buffer.data(), buffer.size(), pipe)) result.output += buffer.data();
  const int status = pclose(pipe);
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

class SynthCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(fs::path(DIVCAM_BINARY_DIR) / "bin" / "divcam")) GTEST_SKIP() << "divcam tool not built";
    dir_ = fs::path(DIVCAM_BINARY_DIR) / "test-scratch" / "synth-cli";
    fs::create_directories(dir_);
  }
  // The truth JSON of `synth rails` at 320x184 with `options`, written as NAME.png; null
  // (and a failure) when the command fails.
  nlohmann::json small_rails_truth(const std::string& options, const std::string& name) {
    const auto r = run("synth rails --size 320x184 --supersampling 1 " + options + " -o " +
                       (dir_ / (name + ".png")).string());
    if (r.status != 0) {
      ADD_FAILURE() << r.output;
      return nullptr;
    }
    std::ifstream file(dir_ / (name + ".json"));
    return nlohmann::json::parse(file);
  }
  fs::path dir_;
};

TEST_F(SynthCli, BoardAndRailsImagesWithTruth) {
  const auto board = run("synth board --alpha -0.25 --size 640x360 -o " + (dir_ / "b.png").string());
  ASSERT_EQ(board.status, 0) << board.output;
  const cv::Mat image = cv::imread((dir_ / "b.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(image.cols, 640);
  std::ifstream truth_file(dir_ / "b.json");
  const auto truth = nlohmann::json::parse(truth_file);
  EXPECT_DOUBLE_EQ(truth["camera"]["lens"]["alpha"].get<double>(), -0.25);
  EXPECT_FALSE(truth["tags"].empty());

  const auto rails = run("synth rails --alpha -0.2 --distance 4.5 --size 640x360 --supersampling 2 -o " +
                         (dir_ / "r.png").string() + " --json");
  ASSERT_EQ(rails.status, 0) << rails.output;
  std::ifstream rails_file(dir_ / "r.json");
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(rails_file)["track_distance"].get<double>(), 4.5);
  EXPECT_NE(rails.output.find("\"files\""), std::string::npos);
}

TEST_F(SynthCli, TracksDecoysAndCurveReachTheTruth) {
  const auto r = run("synth rails --alpha -0.2 --size 320x184 --supersampling 1 --tracks -4.7,0,4.5,9.2 "
                     "--decoy platform:11 --decoy kerb:-6.6 --curve-radius -500 --curve-start 30 -o " +
                     (dir_ / "t.png").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(cv::imread((dir_ / "t.png").string(), cv::IMREAD_UNCHANGED).cols, 320);
  std::ifstream truth_file(dir_ / "t.json");
  const auto truth = nlohmann::json::parse(truth_file);
  const double centers[] = {-4.7, 0.0, 4.5, 9.2};
  ASSERT_EQ(truth["tracks"].size(), 4u);
  for (int t = 0; t < 4; ++t) {
    EXPECT_DOUBLE_EQ(truth["tracks"][t]["x"].get<double>(), centers[t]);
    EXPECT_DOUBLE_EQ(truth["tracks"][t]["rails"][1]["x"].get<double>(), centers[t] + 0.75);
    EXPECT_EQ(truth["tracks"][t]["rails"][0]["center"]["scene_line"].size(), 3u);
  }
  EXPECT_EQ(truth["ego_track"], 1);
  ASSERT_EQ(truth["pairs"].size(), 3u);
  for (int p = 0; p < 3; ++p) {
    EXPECT_EQ(truth["pairs"][p]["left"], p);
    EXPECT_EQ(truth["pairs"][p]["right"], p + 1);
    EXPECT_DOUBLE_EQ(truth["pairs"][p]["distance"].get<double>(), centers[p + 1] - centers[p]);
  }
  // The four rails of old: the ego track's and its right neighbour's.
  EXPECT_EQ(truth["rails_pair"], 1);
  EXPECT_DOUBLE_EQ(truth["track_distance"].get<double>(), 4.5);
  ASSERT_EQ(truth["rails"].size(), 4u);
  EXPECT_DOUBLE_EQ(truth["rails"][0]["x"].get<double>(), -0.75);
  ASSERT_EQ(truth["decoys"].size(), 2u);
  EXPECT_EQ(truth["decoys"][0]["kind"], "platform");
  EXPECT_DOUBLE_EQ(truth["decoys"][0]["x"].get<double>(), 11.0);
  EXPECT_EQ(truth["decoys"][0]["beyond"], 1);
  EXPECT_DOUBLE_EQ(truth["decoys"][0]["edge_point"][2].get<double>(),
                   truth["rails_spec"]["platform_height"].get<double>());
  EXPECT_EQ(truth["decoys"][1]["kind"], "kerb");
  EXPECT_EQ(truth["decoys"][1]["edge"]["circle_center"].size(), 3u);
  EXPECT_DOUBLE_EQ(truth["curve"]["radius"].get<double>(), -500.0);
  EXPECT_DOUBLE_EQ(truth["curve"]["start"].get<double>(), 30.0);

  const auto straight = small_rails_truth("", "s");
  ASSERT_FALSE(straight.is_null());
  EXPECT_TRUE(straight["curve"].is_null());
  EXPECT_TRUE(straight["decoys"].empty());
  EXPECT_EQ(straight["tracks"].size(), 2u);
  EXPECT_DOUBLE_EQ(straight["view"]["shutter_travel"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(straight["tracks"][1]["slope"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(straight["pairs"][0]["rate"].get<double>(), 0.0);

  // Converging tracks: each track's slope, each pair's change of distance per metre.
  const auto converging = small_rails_truth("--track-slopes 0.01,-0.02", "p");
  ASSERT_FALSE(converging.is_null());
  EXPECT_NEAR(converging["tracks"][0]["slope"].get<double>(), 0.01, 1e-12);
  EXPECT_NEAR(converging["tracks"][1]["slope"].get<double>(), -0.02, 1e-12);
  EXPECT_NEAR(converging["pairs"][0]["rate"].get<double>(), -0.03, 1e-12);
  EXPECT_DOUBLE_EQ(converging["pairs"][0]["distance"].get<double>(), 4.5);

  // The drive during the shutter: speed x shutter metres, in the truth; a still frame too.
  const auto moving = small_rails_truth("--speed 20 --shutter 0.02", "d");
  ASSERT_FALSE(moving.is_null());
  EXPECT_DOUBLE_EQ(moving["view"]["shutter_travel"].get<double>(), 0.4);
  EXPECT_DOUBLE_EQ(moving["view"]["along"].get<double>(), 0.0);
  EXPECT_GT(cv::norm(cv::imread((dir_ / "d.png").string(), cv::IMREAD_GRAYSCALE),
                     cv::imread((dir_ / "s.png").string(), cv::IMREAD_GRAYSCALE), cv::NORM_L1),
            0.0);
}

TEST_F(SynthCli, PhotoEffectsReachTheImageAndTheTruth) {
  const auto r = run("synth board --alpha -0.2 --size 640x360 --supersampling 2 --motion-blur 6,30 --light-ramp 2,90 "
                     "--occlude 0.3,right --bit-depth 12 --noise 1 -o " + (dir_ / "p.png").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const cv::Mat image = cv::imread((dir_ / "p.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(image.type(), CV_16UC1);
  cv::Mat steps;
  cv::bitwise_and(image, cv::Scalar(15), steps);
  EXPECT_EQ(cv::countNonZero(steps), 0) << "12-bit samples are multiples of 16";
  std::ifstream truth_file(dir_ / "p.json");
  const auto truth = nlohmann::json::parse(truth_file);
  const auto& effects = truth["effects"];
  EXPECT_DOUBLE_EQ(effects["motion_blur_length"].get<double>(), 6.0);
  EXPECT_NEAR(effects["motion_blur_angle_rad"].get<double>(), std::numbers::pi / 6, 1e-12);
  EXPECT_DOUBLE_EQ(effects["light_ramp"].get<double>(), 2.0);
  EXPECT_NEAR(effects["light_gain_plane"][2].get<double>(), 0.5 / 359, 1e-12);  // 1/2 at the top row, 1 at the bottom
  EXPECT_EQ(effects["bit_depth"], 12);
  EXPECT_EQ(effects["full_scale"], 65520);
  const auto& occlusion = truth["occlusion"];
  EXPECT_EQ(occlusion["side"], "right");
  EXPECT_EQ(occlusion["occluder"]["shape"], "ellipse");
  int flagged = 0;
  for (const auto& tag : truth["tags"]) flagged += tag["occluded"].get<bool>();
  EXPECT_EQ(flagged, occlusion["tags_occluded"].get<int>());
  EXPECT_GE(flagged, 0.3 * occlusion["tags_in_image"].get<int>() - 0.5);
}

// --help and the error for an unknown --format name every format the tool accepts.
TEST_F(SynthCli, HelpAndFormatErrorListEveryPixelFormat) {
  const CommandResult help = run("synth --help");
  EXPECT_EQ(help.status, 0) << help.output;
  const CommandResult bad = run("synth board --format RGB565 -o " + (dir_ / "f.png").string());
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_NE(bad.output.find("--format 'RGB565'"), std::string::npos) << bad.output;
  for (const divcam::image::PixelFormat f : divcam::image::pixel_formats()) {
    const std::string name(divcam::image::name(f));
    EXPECT_NE(help.output.find(name), std::string::npos) << name << "\n" << help.output;
    EXPECT_NE(bad.output.find(name), std::string::npos) << name << "\n" << bad.output;
    const CommandResult ok = run("synth board --size 64x48 --format " + name + " -o " + (dir_ / "f.png").string());
    EXPECT_EQ(ok.status, 0) << name << "\n" << ok.output;
  }
}

TEST_F(SynthCli, BadOptionsNameTheProblem) {
  const std::string out = " -o " + (dir_ / "x.png").string();
  const std::pair<std::string, std::string> cases[] = {
      {"synth board --alpha -0.2 --brown 0.1,0.1" + out, "give one lens"},
      {"synth board --board tags:4by6:0.08:0.3" + out, "grid '4by6'"},
      {"synth board --style fancy" + out, "--style 'fancy'"},
      {"synth rails --view sky" + out, "--view 'sky'"},
      {"synth rails --distance 1" + out, "track_distance"},
      {"synth rails --tracks 0,2" + out, "tracks[1] = 2.000000: must be in [2.650000"},
      {"synth rails --tracks 0,3,6,9,12,15,18,21,24" + out, "at most 8"},
      {"synth rails --decoy wall:2" + out, "decoy 'wall:2': expected KIND:X"},
      {"synth rails --decoy platform:3" + out, "track at 4.500000 lies beyond it"},
      {"synth rails --curve-radius 20" + out, "|curve_radius| = 20.000000"},
      {"synth rails --track-slopes 0.01" + out, "track_slopes: 1 given for 2 tracks"},
      {"synth rails --track-slopes 0,-0.05" + out, "tracks 0 and 1 come closer than their sleepers"},
      {"synth board --size 0x0" + out, "size must be WxH"},
      {"synth board -o " + (dir_ / "x.what").string(), "unknown kind"},
      {"synth board --frames 3" + out, "needs a pattern"},
      {"synth board --noise -2" + out, "noise_sigma"},
      {"synth board --motion-blur 500" + out, "motion_blur_length"},
      {"synth board --light-ramp 0.5,90" + out, "light_ramp"},
      {"synth rails --shutter -0.01" + out, "shutter -0.010000: must be in [0, 0.1] seconds"},
      {"synth rails --shutter 0.5" + out, "must be in [0, 0.1] seconds"},
      {"synth board --occlude 1.5" + out, "occlusion fraction"},
      {"synth board --occlude 0.3,up" + out, "--occlude side 'up'"},
      {"synth board --occlude half" + out, "expected FRACTION[,SIDE]"},
      {"synth rails --occlude 0.3" + out, "occlusion needs a board scene"},
      {"synth board --bit-depth 10" + out, "bit_depth"},
      {"synth board --bit-depth 16 --jpeg-quality 80" + out, "needs bit_depth 8"},
      {"synth board --bit-depth 16 -o " + (dir_ / "x.jpg").string(), "more than 8 bits"},
  };
  for (const auto& [arguments, message] : cases) {
    const CommandResult r = run(arguments);
    EXPECT_EQ(r.status, 1) << arguments << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << arguments << "\n" << r.output;
  }
  EXPECT_NE(run("synth sky" + out).status, 0);  // not board or rails (CLI11)
  const CommandResult both = run("synth rails --distance 5 --tracks 0,5" + out);
  EXPECT_NE(both.status, 0);
  EXPECT_NE(both.output.find("excludes"), std::string::npos) << both.output;
}

}  // namespace
