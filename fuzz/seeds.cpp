// fuzz-seeds DIR: writes a small seed corpus for each fuzzer into DIR/<fuzzer>/: valid
// recordings (several chunks, JSON messages, metadata, an empty one), a truncated one,
// and frame messages of every format.
#include <filesystem>
#include <fstream>
#include <iostream>

#include "divcam/record/frame_message.hpp"
#include "divcam/record/recording.hpp"

namespace {

namespace fs = std::filesystem;
using divcam::image::Frame;
using divcam::image::PixelFormat;

Frame pattern_frame(PixelFormat format, int width, int height, std::uint64_t sequence) {
  Frame frame;
  frame.reset(format, width, height);
  auto bytes = frame.bytes();
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i * 7 + sequence);
  frame.info = {static_cast<std::int64_t>(sequence * 33'000'000), sequence};
  return frame;
}

std::vector<std::uint8_t> read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_file(const fs::path& path, std::span<const std::uint8_t> bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

void write_recordings(const fs::path& dir) {
  divcam::record::RecordingOptions options;
  options.mcap.chunk_size = 200;
  {
    divcam::record::RecordingWriter writer((dir / "frames.mcap").string(), options);
    const auto json = writer.add_json_channel("/m", {{"title", "M"}, {"type", "object"}});
    writer.write_calibration({{"alpha", "-0.2"}});
    const PixelFormat formats[] = {PixelFormat::GREY, PixelFormat::YUYV, PixelFormat::NV12};
    for (std::uint64_t i = 0; i < 6; ++i) {
      const auto frame = pattern_frame(formats[i % 3], 8, 4, i);
      writer.write_frame(frame.view(), frame.info);
      writer.write_json(json, i, {{"i", i}});
    }
    writer.close();
  }
  divcam::record::RecordingWriter((dir / "empty.mcap").string()).close();
  auto bytes = read_file(dir / "frames.mcap");
  bytes.resize(bytes.size() / 2);
  write_file(dir / "truncated.mcap", bytes);
}

void write_frame_messages(const fs::path& dir) {
  for (const auto format : {PixelFormat::GREY, PixelFormat::YUYV, PixelFormat::UYVY, PixelFormat::NV12,
                            PixelFormat::YUV420, PixelFormat::BGR24}) {
    const auto frame = pattern_frame(format, 6, 4, 1);
    const auto header = divcam::record::encode_frame_header(frame.view(), frame.info);
    std::vector<std::uint8_t> message(header.begin(), header.end());
    message.insert(message.end(), frame.view().data.begin(), frame.view().data.end());
    write_file(dir / (std::string(divcam::image::name(format)) + ".frame"), message);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz-seeds DIR\n";
    return 2;
  }
  const fs::path root = argv[1];
  fs::create_directories(root / "fuzz_mcap_reader");
  fs::create_directories(root / "fuzz_frame_message");
  write_recordings(root / "fuzz_mcap_reader");
  write_frame_messages(root / "fuzz_frame_message");
  return 0;
}
