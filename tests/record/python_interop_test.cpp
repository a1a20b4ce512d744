// Interoperability with the independent `mcap` package from PyPI, in both directions
// (python/tests/mcap_interop.py). The package lives in the repository's .venv-test,
// which scripts/install-deps creates; without it these tests fail, they never skip.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <random>

#include "divcam/record/recording.hpp"
#include "divcam/record/recording_info.hpp"
#include "test_support.hpp"

namespace divcam::record {
namespace {

const std::filesystem::path kPython = std::filesystem::path(DIVCAM_SOURCE_DIR) / ".venv-test" / "bin" / "python";
const std::filesystem::path kScript = std::filesystem::path(DIVCAM_SOURCE_DIR) / "python" / "tests" / "mcap_interop.py";

// Runs the interop script; returns its exit status, stdout and stderr in `output`.
int run_script(const std::string& arguments, std::string& output, const std::filesystem::path& dir) {
  const auto out = dir / "script.out";
  const std::string command = "'" + kPython.string() + "' '" + kScript.string() + "' " + arguments + " > '" +
                              out.string() + "' 2>&1";
  const int status = std::system(command.c_str());
  const auto bytes = test::read_bytes(out);
  output.assign(bytes.begin(), bytes.end());
  return status;
}

class PythonInterop : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(kPython))
      FAIL() << kPython << " is missing: run scripts/install-deps, which creates .venv-test with the PyPI "
                           "`mcap` package this test checks divcam's files against";
  }
};

TEST_F(PythonInterop, ThePythonPackageReadsDivcamRecordingsAndTheirCrcs) {
  const auto dir = test::scratch_dir();
  const auto path = dir / "divcam.mcap";
  std::mt19937 rng(12);
  std::set<std::string> formats;
  {
    RecordingOptions options;
    options.mcap.chunk_size = 5000;  // several chunks, some with many frames
    RecordingWriter writer(path.string(), options);
    const auto channel = writer.add_json_channel("/divcam/track_distance", {{"title", "divcam.TrackDistance"},
                                                                           {"type", "object"}});
    writer.write_calibration({{"alpha", "-0.2"}});
    const image::PixelFormat kinds[] = {image::PixelFormat::GREY, image::PixelFormat::YUYV, image::PixelFormat::NV12,
                                        image::PixelFormat::BGR24};
    for (int i = 0; i < 30; ++i) {
      const auto frame = test::random_frame(rng, kinds[i % 4], 24, 10, i % 2 == 0 ? 0 : 4,
                                            (std::uint64_t{1} << 32) + i, 1'000'000LL * i);
      writer.write_frame(frame.view(), frame.info);
      // The script names formats by their V4L2 fourcc ("BGR3" for BGR24).
      const auto code = image::fourcc(frame.format());
      const std::string fourcc{static_cast<char>(code), static_cast<char>(code >> 8), static_cast<char>(code >> 16),
                               static_cast<char>(code >> 24)};
      formats.insert(fourcc + " 24x10");
      writer.write_json(channel, 1'000'000ULL * i, {{"distance_m", 4.5}});
    }
    writer.close();
  }
  std::string output;
  ASSERT_EQ(run_script("read '" + path.string() + "' --frames 30", output, dir), 0) << output;
  const auto summary = nlohmann::json::parse(output);
  EXPECT_EQ(summary["frames"], 30);
  EXPECT_EQ(summary["json_messages"], 30);
  EXPECT_EQ(summary["formats"].get<std::set<std::string>>(), formats);
  EXPECT_EQ(summary["metadata"]["divcam.calibration"]["alpha"], "-0.2");
}

TEST_F(PythonInterop, DivcamReadsAFileThePythonPackageWrote) {
  const auto dir = test::scratch_dir();
  const auto path = dir / "python.mcap";
  std::string output;
  ASSERT_EQ(run_script("write '" + path.string() + "'", output, dir), 0) << output;

  std::vector<ReadProblem> problems;
  RecordingReader reader(path.string(), [&](const ReadProblem& p) { problems.push_back(p); });
  ASSERT_TRUE(reader.mcap().summary().has_value());
  image::Frame frame;
  int i = 0;
  for (; reader.next_frame(frame); ++i) {
    EXPECT_EQ(frame.info.sequence, 40u + i);
    EXPECT_EQ(frame.info.timestamp_ns, 1'000'000 + 2'000'000 * i);
    ASSERT_EQ(frame.format(), image::PixelFormat::GREY);
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 16; ++x) ASSERT_EQ(frame.row(y)[x], (7 * i + x + 3 * y) % 256);
  }
  EXPECT_EQ(i, 7);
  EXPECT_TRUE(reader.mcap().reached_data_end());
  EXPECT_TRUE(problems.empty()) << problems.front().message;  // chunk, data and summary CRCs all match

  const auto info = inspect_recording(path.string());
  EXPECT_TRUE(info.from_summary);
  EXPECT_EQ(info.frames, 7u);
  EXPECT_EQ(info.messages, 14u);
  EXPECT_DOUBLE_EQ(info.duration_seconds(), 0.012);
  ASSERT_EQ(info.metadata.size(), 1u);
  EXPECT_EQ(info.metadata[0].entries.at("alpha"), "-0.1");
}

TEST_F(PythonInterop, ZstdChunksAreReportedAsUnsupportedNotMisread) {
  const auto dir = test::scratch_dir();
  const auto path = dir / "zstd.mcap";
  std::string output;
  ASSERT_EQ(run_script("write '" + path.string() + "' --zstd", output, dir), 0) << output;
  std::vector<ReadProblem> problems;
  RecordingReader reader(path.string(), [&](const ReadProblem& p) { problems.push_back(p); });
  image::Frame frame;
  EXPECT_FALSE(reader.next_frame(frame));
  ASSERT_FALSE(problems.empty());
  EXPECT_EQ(problems.front().kind, ReadProblem::Kind::unsupported);
  EXPECT_NE(problems.front().message.find("compressed with 'zstd'"), std::string::npos) << problems.front().message;
}

}  // namespace
}  // namespace divcam::record
