// The node on replayed inputs: frames that fail, frames that change size, the name taken
// before anything else, raw publishing and what a reload applies.
#include <gtest/gtest.h>
#include <signal.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "divcam/calib/calibration_file.hpp"
#include "divcam/calib/lens.hpp"
#include "divcam/core/error.hpp"
#include "divcam/daemon/node.hpp"
#include "divcam/model/division.hpp"
#include "divcam/model/iterated.hpp"
#include "divcam/model/normalization.hpp"
#include "divcam/remap/remap.hpp"
#include "divcam/record/recording.hpp"
#include "divcam/shm/consumer.hpp"
#include "divcam/shm/producer.hpp"
#include "divcam/synth/rails_scene.hpp"
#include "notify_socket.hpp"
#include "raw_client.hpp"

namespace divcam::daemon {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

// ctest runs tests in parallel processes: paths and segment names carry the pid.
class NodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = fs::temp_directory_path() / ("divcam_node_" + test + "_" + std::to_string(getpid()));
    fs::create_directories(dir_);
    shm_name_ = "divcam-node-test-" + std::to_string(getpid());
    block_signals();  // Node::run() waits for them on this thread
  }
  void TearDown() override {
    fs::remove_all(dir_);
    shm::Producer::remove(shm_name_);
  }

  // A replay of `uri` that processes every frame, at a fixed alpha, rails off.
  Config replay(const std::string& uri) const {
    Config c;
    c.source.uri = uri;
    c.source.real_time = false;
    c.source.lossless = true;
    c.calibration.alpha = -0.2;
    c.rails.enabled = false;
    c.http.enabled = false;
    c.publish.shm_name = shm_name_;
    return c;
  }

  // What a viewer of divcamd's live view gets from a node of `c` (looping its source, HTTP
  // on a free port): /healthz, /, and /stream until it has sent three frames.
  struct LiveView {
    std::string health, page, stream;
  };
  LiveView view_live(Config c) const {
    c.source.loop = true;
    c.http.enabled = true;
    c.http.port = 0;
    c.http.stream_fps = 20;
    auto sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(64);
    const auto previous = spdlog::default_logger();
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("test", sink));
    Node node(c);
    LiveView live;
    std::thread viewer([&] {
      const auto deadline = std::chrono::steady_clock::now() + 20s;
      int port = 0;
      while (port == 0 && std::chrono::steady_clock::now() < deadline) {
        for (const auto& line : sink->last_formatted())
          if (const auto at = line.find("HTTP on 127.0.0.1:"); at != std::string::npos) port = std::stoi(line.substr(at + 18));
        std::this_thread::sleep_for(5ms);
      }
      while (node.metrics().frames_published == 0 && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(5ms);
      live.health = RawClient::exchange(port, "GET /healthz HTTP/1.1\r\n\r\n", 2s);
      live.page = RawClient::exchange(port, "GET / HTTP/1.1\r\n\r\n", 2s);
      RawClient viewer_client(port);
      viewer_client.send_text("GET /stream HTTP/1.1\r\n\r\n");
      const auto boundaries = [&] {
        std::size_t n = 0;
        for (auto at = live.stream.find("--divcam-frame"); at != std::string::npos;
             at = live.stream.find("--divcam-frame", at + 1))
          ++n;
        return n;
      };
      while (boundaries() < 3 && std::chrono::steady_clock::now() < deadline) live.stream += viewer_client.receive(100ms);
      kill(getpid(), SIGTERM);
    });
    node.run();
    viewer.join();
    spdlog::set_default_logger(previous);
    return live;
  }

  // The first whole part of a /stream response: the JPEG between its head and the next
  // boundary, decoded with `flags` (empty when there is none).
  static cv::Mat first_stream_frame(const std::string& stream, int flags) {
    const std::size_t body = stream.find("\r\n\r\n", stream.find("--divcam-frame"));
    const std::size_t next = stream.find("\r\n--divcam-frame", body);
    if (body == std::string::npos || next == std::string::npos) {
      ADD_FAILURE() << "no two parts of /stream";
      return {};
    }
    const std::vector<std::uint8_t> jpeg(stream.begin() + static_cast<long>(body) + 4,
                                         stream.begin() + static_cast<long>(next));
    return cv::imdecode(jpeg, flags);
  }

  std::string image(const std::string& name, int width, int height) const {
    cv::Mat grey(height, width, CV_8UC1);
    for (int v = 0; v < height; ++v)
      for (int u = 0; u < width; ++u) grey.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>((u * 7 + v * 3) & 0xFF);
    const std::string path = (dir_ / name).string();
    EXPECT_TRUE(cv::imwrite(path, grey));
    return path;
  }

  // An MJPEG recording of `frames` 64x48 frames; those in `bad` hold bytes that do not
  // decode (a camera's corrupt frame).
  std::string mjpeg_recording(int frames, const std::vector<int>& bad) const {
    const cv::Mat grey = cv::imread(image("f.png", 64, 48), cv::IMREAD_GRAYSCALE);
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", grey, jpeg);
    const std::vector<std::uint8_t> garbage{0xFF, 0xD8, 0x00, 0x01, 0x02, 0x03, 0xFF, 0xD9};
    const std::string path = (dir_ / "mjpeg.mcap").string();
    record::RecordingWriter writer(path);
    for (int i = 0; i < frames; ++i) {
      const auto& bytes = std::find(bad.begin(), bad.end(), i) != bad.end() ? garbage : jpeg;
      image::FrameInfo info;
      info.sequence = static_cast<std::uint64_t>(i);
      info.timestamp_ns = 1'000'000'000 + i * 33'000'000LL;
      writer.write_frame({image::PixelFormat::MJPEG, 64, 48, 0, bytes}, info);
    }
    writer.close();
    return path;
  }

  // Runs a node on `c`, a source of one frame, and returns the frame it published.
  shm::ReceivedFrame the_published_frame(const Config& c) const {
    Node node(c);
    EXPECT_EQ(node.run().frames_published, 1u);
    auto consumer = shm::Consumer::attach(shm_name_, 1s);
    shm::ReceivedFrame frame;
    EXPECT_TRUE(consumer.latest(frame, 1s));
    return frame;
  }

  fs::path dir_;
  std::string shm_name_;
};

TEST_F(NodeTest, AnUndecodableFrameIsDroppedAndTheNodeGoesOn) {
  Node node(replay(mjpeg_recording(6, {2})));
  const NodeSummary summary = node.run();
  EXPECT_EQ(summary.stop_reason, "the source ended");
  EXPECT_EQ(summary.stop_cause, StopCause::source_ended);
  EXPECT_EQ(exit_code(summary.stop_cause), 0);
  EXPECT_EQ(summary.frames_published, 5u);
  EXPECT_EQ(node.metrics().dropped(DropReason::processing_error), 1u);
}

TEST_F(NodeTest, FramesThatFailForTheConfiguredTimeStopTheNodeAsAFailure) {
  Config c = replay(mjpeg_recording(4, {0, 1, 2, 3}));
  c.source.loop = true;
  c.source.fail_after_s = 0.2;
  Node node(c);
  const auto start = std::chrono::steady_clock::now();
  const NodeSummary summary = node.run();
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
  EXPECT_EQ(summary.stop_cause, StopCause::processing_failed);
  EXPECT_EQ(exit_code(summary.stop_cause), 1);
  EXPECT_NE(summary.stop_reason.find("processing failed: corrupt MJPEG frame"), std::string::npos)
      << summary.stop_reason;
  EXPECT_EQ(summary.frames_published, 0u);
  EXPECT_GT(node.metrics().dropped(DropReason::processing_error), 1u);
}

TEST_F(NodeTest, AFrameSizeChangeRebuildsTheLutAndTheSegment) {
  for (const char* name : {"a.png", "b.png", "c.png"}) image(name, 64, 48);
  for (const char* name : {"d.png", "e.png"}) image(name, 96, 72);
  Node node(replay(dir_.string()));
  const NodeSummary summary = node.run();
  EXPECT_EQ(summary.stop_reason, "the source ended");
  EXPECT_EQ(summary.stop_cause, StopCause::source_ended);
  EXPECT_EQ(summary.frames_published, 5u);
  EXPECT_EQ(node.metrics().dropped(DropReason::processing_error), 0u);
  auto consumer = shm::Consumer::attach(shm_name_, 1s);
  EXPECT_EQ(consumer.header().width, 96u);
  EXPECT_EQ(consumer.header().height, 72u);
}

// Taken before calibrating from the board (which takes seconds on a real camera): the
// node fails at once, and its capture never starts.
TEST_F(NodeTest, ANameInUseFailsBeforeCalibration) {
  shm::ProducerConfig pc;
  pc.width = 64;
  pc.height = 48;
  const shm::Producer other = shm::Producer::create(shm_name_, pc);
  Config c = replay("synth:board?size=320x240");
  c.calibration.alpha.reset();
  c.calibration.board = "kalibr:6x6:0.088:0.3";
  Node node(c);
  try {
    node.run();
    FAIL() << "a second producer of the name must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("in use"), std::string::npos) << e.what();
  }
  EXPECT_EQ(node.metrics().frames_captured, 0u);
}

TEST_F(NodeTest, UndistortDisabledPublishesTheFramesAsTheyCame) {
  const std::string path = image("raw.png", 64, 48);
  Config c = replay(path);
  c.undistort.enabled = false;
  const shm::ReceivedFrame frame = the_published_frame(c);
  ASSERT_FALSE(frame.pixels.empty());
  EXPECT_EQ(frame.frame.alpha, 0.0);  // not undistorted
  const cv::Mat expected = cv::imread(path, cv::IMREAD_GRAYSCALE);
  const image::FrameView view = frame.view();
  ASSERT_EQ(view.width, 64);
  for (int v = 0; v < 48; ++v)
    ASSERT_EQ(std::memcmp(view.data.data() + v * view.stride, expected.ptr(v), 64), 0) << "row " << v;
}

// An iterated2 file: the node undistorts with Eq. 35 and its two alphas, building the map
// the way `divcam undistort --calib` does (calib::lens_of), not with the file's
// one-parameter alpha. The node runs three remap threads (its remap::ThreadPool), the
// references one.
TEST_F(NodeTest, AnIteratedCalibrationFileUndistortsAsDivcamUndistortDoes) {
  const std::string path = image("iterated.png", 64, 48);
  calib::Calibration file;
  file.model = calib::LensModel::iterated2;
  file.alpha = -0.05;  // the best division fit, unlike the two stages below
  file.alpha1 = -0.3;
  file.alpha2 = 0.12;
  file.center_px = {1.5, -1.0};
  file.width = 64;
  file.height = 48;
  const std::string calibration = (dir_ / "iterated.toml").string();
  calib::write_calibration(file, calibration);
  Config c = replay(path);
  c.calibration.alpha.reset();
  c.calibration.file = calibration;
  c.undistort.threads = 3;
  const shm::ReceivedFrame frame = the_published_frame(c);
  ASSERT_FALSE(frame.pixels.empty());
  const image::FrameView published = frame.view();

  const cv::Mat source = cv::imread(path, cv::IMREAD_GRAYSCALE);
  const image::FrameView view{image::PixelFormat::GREY, source.cols, source.rows, source.step,
                              {source.data, source.step * source.rows}};
  const auto remapped = [&](const remap::UndistortMap& map) {
    image::Frame out;
    remap::remap(map, view, image::PixelFormat::GREY, out);
    return out;
  };
  // `divcam undistort --calib`'s map, and the same lens written out by hand.
  const calib::Lens lens = calib::lens_of(calib::read_calibration(calibration), 64, 48);
  const image::Frame undistorted = remapped(remap::UndistortMap(lens.normalization, lens.radial));
  const image::Frame by_hand = remapped(remap::UndistortMap(model::Normalization(64, 48, file.center_px),
                                                            model::IteratedDivisionModel({-0.3, 0.12})));
  const image::Frame division = remapped(remap::UndistortMap(model::Normalization(64, 48, file.center_px),
                                                             model::DivisionModel(file.alpha)));
  ASSERT_EQ(published.width, undistorted.width());
  ASSERT_EQ(published.height, undistorted.height());
  bool differs_from_division = false;
  for (int v = 0; v < published.height; ++v) {
    const std::uint8_t* row = published.data.data() + v * published.stride;
    ASSERT_EQ(std::memcmp(row, undistorted.view().data.data() + v * undistorted.view().stride, 64), 0) << "row " << v;
    ASSERT_EQ(std::memcmp(row, by_hand.view().data.data() + v * by_hand.view().stride, 64), 0) << "row " << v;
    differs_from_division |= std::memcmp(row, division.view().data.data() + v * division.view().stride, 64) != 0;
  }
  EXPECT_TRUE(differs_from_division) << "the two alphas must give another image than alpha alone";
}

// The live view of a running node: /stream's frames are the undistorted frames scaled to
// stream_width, /healthz is well while frames flow, / is the page.
TEST_F(NodeTest, TheLiveViewStreamsTheUndistortedFrames) {
  cv::Mat board(240, 320, CV_8UC1);  // squares whose edges the undistortion moves
  for (int v = 0; v < board.rows; ++v)
    for (int u = 0; u < board.cols; ++u) board.at<std::uint8_t>(v, u) = (u / 40 + v / 40) % 2 ? 220 : 30;
  const std::string path = (dir_ / "board.png").string();
  ASSERT_TRUE(cv::imwrite(path, board));
  Config c = replay(path);
  c.http.stream_width = 160;
  const LiveView live = view_live(c);
  EXPECT_EQ(live.health.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << live.health;
  EXPECT_EQ(live.page.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << live.page.substr(0, 200);
  const cv::Mat shown = first_stream_frame(live.stream, cv::IMREAD_GRAYSCALE);
  ASSERT_EQ(shown.cols, 160);
  ASSERT_EQ(shown.rows, 120);

  const image::FrameView view{image::PixelFormat::GREY, board.cols, board.rows, board.step,
                              {board.data, board.step * board.rows}};
  image::Frame undistorted;
  remap::remap(remap::UndistortMap(model::Normalization(320, 240), model::DivisionModel(-0.2)), view,
               image::PixelFormat::GREY, undistorted);
  const cv::Mat full(240, 320, CV_8UC1, const_cast<std::uint8_t*>(undistorted.view().data.data()),
                     undistorted.view().stride);
  cv::Mat expected, raw;
  cv::resize(full, expected, {160, 120}, 0, 0, cv::INTER_AREA);
  cv::resize(board, raw, {160, 120}, 0, 0, cv::INTER_AREA);
  const double to_undistorted = cv::norm(shown, expected, cv::NORM_L1) / shown.total();
  const double to_raw = cv::norm(shown, raw, cv::NORM_L1) / shown.total();
  EXPECT_LT(to_undistorted, 4.0) << "mean grey-level difference to the undistorted frame";
  EXPECT_GT(to_raw, 3 * to_undistorted) << "the stream is not the raw frame";
}

// With [http] stream_overlay the stream shows the measured rails: where each true rail
// crosses a row of the lower half (its scene line through the output's pixels, policy
// "center": scale 1, xi = (u - (w - 1) / 2) / half the diagonal, Eq. 1) the stream's pixel
// is the overlay's green; without the overlay none is.
TEST_F(NodeTest, TheStreamOverlayDrawsTheMeasuredRails) {
  synth::Camera camera;
  camera.width = 640;
  camera.height = 368;
  camera.lens = synth::DivisionLens{-0.2};
  synth::RailsSpec spec;
  spec.track_distance = 4.5;
  synth::Effects effects;
  effects.noise_sigma = 2.0;
  const synth::RailsRendering scene = synth::render_rails(camera, spec, synth::RailsView::cab(), effects);
  const std::string path = (dir_ / "rails.png").string();
  ASSERT_TRUE(cv::imwrite(path, scene.image));
  ASSERT_EQ(scene.truth.rails.size(), 4u);
  Config c = replay(path);  // alpha -0.2, the scene's
  c.rails.enabled = true;
  c.http.stream_width = 0;
  const double half_diagonal = 0.5 * std::hypot(camera.width, camera.height);
  const double cu = 0.5 * (camera.width - 1), cv_ = 0.5 * (camera.height - 1);
  // How many of the crossings sampled have a green pixel within a pixel of them.
  const auto green_crossings = [&](bool overlay) {
    c.http.stream_overlay = overlay;
    const cv::Mat shown = first_stream_frame(view_live(c).stream, cv::IMREAD_COLOR);
    EXPECT_EQ(shown.cols, camera.width);
    std::pair<int, int> found{0, 0};  // green, sampled
    if (shown.cols != camera.width || shown.rows != camera.height) return found;
    for (const synth::RailTruth& rail : scene.truth.rails) {
      const model::Vec3& l = rail.center.scene_line;
      for (int v = camera.height * 6 / 10; v < camera.height - 4; v += 8) {
        const double u = cu + half_diagonal * (-(l.y() * (v - cv_) / half_diagonal + l.z()) / l.x());
        if (!(u >= 2 && u < camera.width - 3)) continue;
        ++found.second;
        bool green = false;
        for (int du = -1; du <= 1; ++du) {
          const cv::Vec3b p = shown.at<cv::Vec3b>(v, static_cast<int>(std::lround(u)) + du);
          green = green || (p[1] > 150 && p[1] > p[0] + 80 && p[1] > p[2] + 80);
        }
        found.first += green;
      }
    }
    return found;
  };
  const auto [with_overlay, sampled] = green_crossings(true);
  ASSERT_GT(sampled, 20);
  EXPECT_GE(with_overlay, sampled * 9 / 10) << "of " << sampled << " crossings of the true rails";
  const auto [without_overlay, sampled_again] = green_crossings(false);
  EXPECT_EQ(sampled_again, sampled);
  EXPECT_EQ(without_overlay, 0) << "green where nothing is drawn";
}

// SIGHUP: the live keys are applied and said so, every other changed key is named in a
// warning.
TEST_F(NodeTest, AReloadAppliesLiveKeysAndNamesTheOthers) {
  const std::string path = (dir_ / "node.toml").string();
  const std::string frame = image("loop.png", 64, 48);
  auto write = [&](double alpha, int slots, const char* level) {
    std::ofstream(path) << "[source]\nuri = \"" << frame
                        << "\"\nloop = true\n[calibration]\nalpha = " << alpha << "\n[rails]\nenabled = false\n"
                        << "[publish]\nshm_name = \"" << shm_name_ << "\"\nslots = " << slots
                        << "\n[http]\nenabled = false\n[logging]\nlevel = \"" << level << "\"\n";
  };
  write(-0.2, 4, "info");
  auto sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(64);
  const auto previous = spdlog::default_logger();
  spdlog::set_default_logger(std::make_shared<spdlog::logger>("test", sink));
  Node node(load_config(path), path);
  std::thread driver([&] {
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (node.metrics().frames_published == 0 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(5ms);
    write(-0.1, 8, "warn");
    kill(getpid(), SIGHUP);
    while (node.metrics().alpha != -0.1 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(5ms);
    kill(getpid(), SIGTERM);
  });
  const NodeSummary summary = node.run();
  driver.join();
  spdlog::set_default_logger(previous);
  EXPECT_EQ(summary.stop_reason, "SIGTERM");
  EXPECT_EQ(summary.stop_cause, StopCause::signal);
  EXPECT_EQ(exit_code(summary.stop_cause), 0);
  EXPECT_EQ(summary.alpha, -0.1);
  std::string log;
  for (const auto& line : sink->last_formatted()) log += line;
  EXPECT_NE(log.find("reload: publish.slots changed; restart divcamd to apply"), std::string::npos) << log;
  EXPECT_NE(log.find("applied calibration.alpha, logging.level"), std::string::npos) << log;
}

// WATCHDOG=1 comes while frames flow and stops when they stop: a replay paced in real time
// whose ten frames (a third of a second) are followed by one due ten seconds later, a
// camera that stalls.
TEST_F(NodeTest, TheWatchdogIsFedOnlyWhileFramesFlow) {
  const std::string path = (dir_ / "stall.mcap").string();
  {
    const std::vector<std::uint8_t> grey(64 * 48, 128);
    record::RecordingWriter writer(path);
    for (int i = 0; i <= 10; ++i) {
      image::FrameInfo info;
      info.sequence = static_cast<std::uint64_t>(i);
      info.timestamp_ns = 1'000'000'000LL + (i < 10 ? i * 33'000'000LL : 10'000'000'000LL);
      writer.write_frame({image::PixelFormat::GREY, 64, 48, 64, grey}, info);
    }
    writer.close();
  }
  Config c = replay(path);
  c.source.real_time = true;
  c.source.lossless = false;
  NotifySocket socket(50ms);
  setenv("WATCHDOG_USEC", "200000", 1);  // pings every 100 ms
  unsetenv("WATCHDOG_PID");
  Node node(c);
  unsetenv("WATCHDOG_USEC");
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::chrono::steady_clock::duration> pings;
  std::chrono::steady_clock::duration last_frame{};
  std::thread listener([&] {
    std::uint64_t published = 0;
    while (std::chrono::steady_clock::now() - start < 1500ms) {
      if (socket.receive() == "WATCHDOG=1") pings.push_back(std::chrono::steady_clock::now() - start);
      if (node.metrics().frames_published != published) {
        published = node.metrics().frames_published;
        last_frame = std::chrono::steady_clock::now() - start;
      }
    }
    kill(getpid(), SIGTERM);
  });
  const NodeSummary summary = node.run();
  listener.join();
  EXPECT_EQ(summary.frames_published, 10u);
  ASSERT_GE(pings.size(), 2u) << "WATCHDOG=1 while the first frames flowed";
  // One more ping may report the last interval that had frames; none after that.
  EXPECT_LE(pings.back(), last_frame + 250ms) << "a ping " << std::chrono::duration<double>(pings.back()).count()
                                               << " s in, frames stopped at "
                                               << std::chrono::duration<double>(last_frame).count() << " s";
}

}  // namespace
}  // namespace divcam::daemon
