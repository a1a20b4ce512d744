// `divcam synth`: the "Must show" commands write images with truth JSON, and bad
// options fail with a specific message and exit code 1. Runs the built tool; skipped when
// the tool has not been built in this build tree.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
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
  };
  for (const auto& [arguments, message] : cases) {
    const CommandResult r = run(arguments);
    EXPECT_EQ(r.status, 1) << arguments << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << arguments << "\n" << r.output;
  }
  EXPECT_NE(run("synth sky" + out).status, 0);  // not board or rails (CLI11)
}

}  // namespace
