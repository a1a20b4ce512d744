// fuzz-seeds DIR: writes a small seed corpus for each fuzzer into DIR/<fuzzer>/: valid
// recordings (several chunks, JSON messages, metadata, an empty one), a truncated one,
// frame messages of every format (divcam.RawFrame, foxglove.RawImage, a
// CompressedImage), shared-memory headers (object size, then header), the example daemon
// configs, calibration files, board specs, board TOML and Kalibr YAML (a first byte
// choosing the reader), live-source URIs and HTTP request heads.
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string_view>
#include <utility>

#include "divcam/calib/calibration_file.hpp"
#include "divcam/record/foxglove_image.hpp"
#include "divcam/record/frame_message.hpp"
#include "divcam/record/recording.hpp"
#include "divcam/record/ros2_image.hpp"
#include "segment.hpp"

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
    auto ros2 = options;
    ros2.image_schemas = divcam::record::ImageSchemas::ros2;
    divcam::record::RecordingWriter writer((dir / "ros2.mcap").string(), ros2);
    for (std::uint64_t i = 0; i < 4; ++i) {
      const auto frame = pattern_frame(i % 2 == 0 ? PixelFormat::GREY : PixelFormat::YUYV, 8, 4, i);
      writer.write_frame(frame.view(), frame.info);
    }
    writer.close();
  }
  {
    divcam::record::RecordingWriter writer((dir / "frames.mcap").string(), options);
    const auto json = writer.add_json_channel("/m", {{"title", "M"}, {"type", "object"}});
    writer.write_calibration({{"alpha", "-0.2"}});
    // RawImage frames, and YUV420 ones on a divcam.RawFrame channel.
    const PixelFormat formats[] = {PixelFormat::GREY, PixelFormat::YUYV, PixelFormat::NV12, PixelFormat::YUV420};
    for (std::uint64_t i = 0; i < 8; ++i) {
      const auto frame = pattern_frame(formats[i % 4], 8, 4, i);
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
    if (const auto encoding = divcam::record::raw_image_encoding(frame.view())) {
      divcam::record::encode_image_prefix(frame.view(), frame.info.timestamp_ns, "camera", message);
      message.insert(message.end(), frame.view().data.begin(), frame.view().data.end());
      write_file(dir / (std::string(*encoding) + ".rawimage"), message);
    }
    if (const auto encoding = divcam::record::ros2_image_encoding(frame.view())) {
      divcam::record::encode_ros2_image_prefix(frame.view(), frame.info.timestamp_ns, "camera", message);
      message.insert(message.end(), frame.view().data.begin(), frame.view().data.end());
      write_file(dir / (std::string(*encoding) + ".ros2image"), message);
    }
  }
  // A CompressedImage: a JPEG's markers up to its frame header (SOF0, 6x4), as the
  // decoder reads them.
  const std::vector<std::uint8_t> jpeg = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x04, 0x4A, 0x46, 0xFF, 0xC0, 0x00, 0x0B,
                                          0x08, 0x00, 0x04, 0x00, 0x06, 0x01, 0x01, 0x11, 0x00, 0xFF, 0xD9};
  const divcam::image::FrameView mjpeg{PixelFormat::MJPEG, 6, 4, 0, jpeg};
  std::vector<std::uint8_t> message;
  divcam::record::encode_image_prefix(mjpeg, 1'000'000'000, "camera", message);
  message.insert(message.end(), jpeg.begin(), jpeg.end());
  write_file(dir / "jpeg.compressedimage", message);
  divcam::record::encode_ros2_image_prefix(mjpeg, 1'000'000'000, "camera", message);
  message.insert(message.end(), jpeg.begin(), jpeg.end());
  write_file(dir / "jpeg.ros2compressedimage", message);
}

// As fuzz_shm_header reads them: the object's size, then the header's constant part.
void write_shm_header(const fs::path& path, const divcam_shm_header& h, std::uint64_t object_size) {
  std::vector<std::uint8_t> bytes(sizeof object_size + offsetof(divcam_shm_header, wake_futex));
  std::memcpy(bytes.data(), &object_size, sizeof object_size);
  std::memcpy(bytes.data() + sizeof object_size, &h, bytes.size() - sizeof object_size);
  write_file(path, bytes);
}

void write_shm_headers(const fs::path& dir) {
  struct Seed {
    const char* name;
    PixelFormat format;
    int width, height;
    std::uint32_t slots;
    std::uint64_t capacity;  // 0: one frame
  };
  const Seed seeds[] = {{"grey", PixelFormat::GREY, 64, 8, 2, 0},
                        {"nv12", PixelFormat::NV12, 640, 480, 4, 0},
                        {"bgr", PixelFormat::BGR24, 1920, 1080, 8, 0},
                        {"mjpeg", PixelFormat::MJPEG, 1280, 720, 3, 200000}};
  for (const Seed& seed : seeds) {
    const std::size_t stride = divcam::image::min_stride(seed.format, seed.width);
    const std::uint64_t capacity =
        seed.capacity ? seed.capacity
                      : divcam::image::frame_bytes(seed.format, seed.width, seed.height, stride);
    const auto l = divcam::shm::detail::layout(seed.slots, capacity);
    divcam_shm_header h{};
    h.magic = DIVCAM_SHM_MAGIC;
    h.abi_version = DIVCAM_SHM_ABI_VERSION;
    h.header_size = DIVCAM_SHM_HEADER_SIZE;
    h.slot_header_size = DIVCAM_SHM_SLOT_HEADER_SIZE;
    h.slot_count = seed.slots;
    h.slot_size = l.slot_size;
    h.slots_offset = l.slots_offset;
    h.segment_size = l.segment_size;
    h.pixel_capacity = capacity;
    h.fourcc = divcam::image::fourcc(seed.format);
    h.width = static_cast<std::uint32_t>(seed.width);
    h.height = static_cast<std::uint32_t>(seed.height);
    h.stride = static_cast<std::uint32_t>(stride);
    h.epoch = 1;
    h.state = DIVCAM_SHM_STATE_LIVE;
    write_shm_header(dir / (std::string(seed.name) + ".header"), h, l.segment_size);
    if (seed.format == PixelFormat::GREY) {
      // The layout sum that wrapped: 2^64 - 255 pixel bytes in one page per slot.
      divcam_shm_header wrapping = h;
      wrapping.pixel_capacity = ~std::uint64_t{0} - 254;
      wrapping.slot_size = 4096;
      wrapping.segment_size = 4096 + seed.slots * 4096;
      write_shm_header(dir / "wrapping.header", wrapping, wrapping.segment_size);
    }
  }
}

void write_text(const fs::path& path, std::string_view text) {
  write_file(path, {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
}

void write_configs(const fs::path& dir) {
  for (const auto& entry : fs::directory_iterator(DIVCAM_CONFIG_DIR))
    if (entry.path().extension() == ".toml") fs::copy_file(entry.path(), dir / entry.path().filename());
  write_text(dir / "small.toml",
             "[source]\nuri = \"synth:rails?size=64x48\"\nfail_after_s = 2\n[calibration]\nalpha = -0.2\n"
             "[undistort]\npolicy = \"scale:0.5\"\nenabled = true\n[publish]\nshm_name = \"x\"\nslots = 3\n"
             "mode = \"0600\"\n[http]\nbind = \"::1\"\nport = 0\n[logging]\nlevel = \"debug\"\n");
}

void write_calibrations(const fs::path& dir) {
  divcam::calib::Calibration c;
  c.alpha = -0.21;
  c.alpha_sigma = 0.001;
  c.width = 1280;
  c.height = 720;
  c.lines = 40;
  c.points = 4000;
  c.frames = 3;
  c.board = "kalibr:6x6:0.088:0.3";
  write_text(dir / "division.toml", divcam::calib::format_calibration(c));
  c.model = divcam::calib::LensModel::iterated2;
  c.alpha1 = -0.2;
  c.alpha2 = 0.01;
  c.center_px = {3.5, -2.0};
  write_text(dir / "iterated2.toml", divcam::calib::format_calibration(c));
}

void write_boards(const fs::path& dir) {
  using namespace std::literals;
  const std::pair<const char*, std::string_view> seeds[] = {
      {"spec-kalibr", "\0kalibr:6x6:0.088:0.3"sv},
      {"spec-tags", "\0tags:4x6:0.08:0.3:tag36h11:10"sv},
      {"spec-41h12", "\0tags:3x3:0.05:0.8:tagStandard41h12"sv},
      {"toml-top", "\1style = \"standard\"\nrows = 4\ncols = 6\ntag_size = 0.08\nspacing = 0.3\n"sv},
      {"toml-board", "\1[board]\nstyle = \"kalibr\"\nrows = 6\ncols = 6\ntag_size = 0.088\nspacing = 0.3\n"
                     "family = \"tag36h11\"\nfirst_id = 0\n"sv},
      {"kalibr-yaml", "\2target_type: 'aprilgrid'\ntagCols: 6\ntagRows: 6\ntagSize: 0.088\ntagSpacing: 0.3\n"sv},
  };
  for (const auto& [name, text] : seeds) write_text(dir / name, text);
}

void write_uris(const fs::path& dir) {
  const std::pair<const char*, std::string_view> seeds[] = {
      {"v4l2", "v4l2:/dev/video0?format=MJPEG&size=1920x1080&fps=30&buffers=4&ctrl.exposure_absolute=100"},
      {"by-id", "v4l2:by-id:usb-Cam-video-index0?raw=1"},
      {"libcamera", "libcamera:0?format=NV12&size=640x480&fps=29.97&ctrl.ExposureTime=10000"},
      {"bare", "/dev/video2?size=320x240"},
  };
  for (const auto& [name, text] : seeds) write_text(dir / name, text);
}

void write_http_requests(const fs::path& dir) {
  const std::pair<const char*, std::string_view> seeds[] = {
      {"metrics", "GET /metrics HTTP/1.1\r\nHost: localhost\r\nAccept: */*\r\n\r\n"},
      {"head", "HEAD /status?x=1 HTTP/1.0\r\n\r\n"},
      {"post", "POST /metrics HTTP/1.1\r\nContent-Length: 200000000\r\n\r\n"},
      {"chunked", "GET /snapshot.jpg HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n"},
      {"http2", "GET / HTTP/2\r\n\r\n"},
  };
  for (const auto& [name, text] : seeds) write_text(dir / name, text);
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
  fs::create_directories(root / "fuzz_shm_header");
  write_recordings(root / "fuzz_mcap_reader");
  write_frame_messages(root / "fuzz_frame_message");
  write_shm_headers(root / "fuzz_shm_header");
  for (const char* fuzzer : {"fuzz_daemon_config", "fuzz_calibration_file", "fuzz_board_spec", "fuzz_source_uri",
                             "fuzz_http_request"})
    fs::create_directories(root / fuzzer);
  write_configs(root / "fuzz_daemon_config");
  write_calibrations(root / "fuzz_calibration_file");
  write_boards(root / "fuzz_board_spec");
  write_uris(root / "fuzz_source_uri");
  write_http_requests(root / "fuzz_http_request");
  return 0;
}
