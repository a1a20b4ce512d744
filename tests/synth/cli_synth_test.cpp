// `divcam synth`: the "Must show" commands write images with truth JSON, and bad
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

TEST_F(SynthCli, BadOptionsNameTheProblem) {
  const std::string out = " -o " + (dir_ / "x.png").string();
  const std::pair<std::string, std::string> cases[] = {
      {"synth board --alpha -0.2 --brown 0.1,0.1" + out, "give one lens"},
      {"synth board --board tags:4by6:0.08:0.3" + out, "grid '4by6'"},
      {"synth board --style fancy" + out, "--style 'fancy'"},
      {"synth rails --view sky" + out, "--view 'sky'"},
      {"synth rails --distance 1" + out, "track_distance"},
      {"synth board --size 0x0" + out, "size must be WxH"},
      {"synth board -o " + (dir_ / "x.what").string(), "unknown kind"},
      {"synth board --frames 3" + out, "needs a pattern"},
      {"synth board --noise -2" + out, "noise_sigma"},
      {"synth board --motion-blur 500" + out, "motion_blur_length"},
      {"synth board --light-ramp 0.5,90" + out, "light_ramp"},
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
}

}  // namespace
