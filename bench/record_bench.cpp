// Recording and replaying 1080p YUYV: the recorder must keep up with a 60 fps camera
// (frames/s is the "fps" counter).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>

#include "divcam/capture/frame_source.hpp"
#include "divcam/record/recording.hpp"

namespace {

constexpr int kWidth = 1920;
constexpr int kHeight = 1080;
// Files are rolled over after this many frames (4 MB each) to bound the disk used.
constexpr int kFramesPerFile = 30;

std::filesystem::path bench_file(const char* name) { return std::filesystem::temp_directory_path() / name; }

divcam::image::Frame yuyv_frame() {
  divcam::image::Frame frame;
  frame.reset(divcam::image::PixelFormat::YUYV, kWidth, kHeight);
  auto bytes = frame.bytes();
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i * 31 + (i >> 12));
  return frame;
}

void write_file(const std::filesystem::path& path, divcam::image::Frame& frame, int frames) {
  divcam::record::RecordingWriter writer(path.string());
  for (int i = 0; i < frames; ++i) {
    frame.info = {16'666'667LL * i, static_cast<std::uint64_t>(i)};
    writer.write_frame(frame.view(), frame.info);
  }
  writer.close();
}

void BM_RecordYuyv1080p(benchmark::State& state) {
  auto frame = yuyv_frame();
  const auto path = bench_file("divcam-record-bench.mcap");
  auto writer = std::make_unique<divcam::record::RecordingWriter>(path.string());
  std::int64_t frames = 0;
  for (auto _ : state) {
    frame.info = {16'666'667 * frames, static_cast<std::uint64_t>(frames)};
    writer->write_frame(frame.view(), frame.info);
    if (++frames % kFramesPerFile == 0) {
      writer->close();
      writer = std::make_unique<divcam::record::RecordingWriter>(path.string());
    }
  }
  writer->close();
  std::filesystem::remove(path);
  state.counters["fps"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.SetBytesProcessed(frames * static_cast<std::int64_t>(frame.view().data.size()));
}
BENCHMARK(BM_RecordYuyv1080p)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReplayYuyv1080p(benchmark::State& state) {
  auto frame = yuyv_frame();
  const auto path = bench_file("divcam-replay-bench.mcap");
  write_file(path, frame, kFramesPerFile);
  divcam::capture::SourceOptions options;
  options.loop = true;
  auto source = divcam::capture::open_source(path.string(), options);
  divcam::image::Frame out;
  std::int64_t frames = 0;
  for (auto _ : state) {
    if (source->read(out, std::chrono::milliseconds(1000)) != divcam::capture::ReadStatus::frame) {
      state.SkipWithError("the replay stopped");
      break;
    }
    benchmark::DoNotOptimize(out.view().data.data());
    ++frames;
  }
  std::filesystem::remove(path);
  state.counters["fps"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.SetBytesProcessed(frames * static_cast<std::int64_t>(frame.view().data.size()));
}
BENCHMARK(BM_ReplayYuyv1080p)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
