// Test support: unique segment names, pattern frames, and child processes that talk to
// the test through pipes.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "divcam/shm/consumer.hpp"
#include "divcam/shm/producer.hpp"
#include "pattern.h"

namespace divcam::shm::test {

using namespace std::chrono_literals;

inline std::int64_t clock_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

inline std::uint64_t load_acquire(const std::uint64_t& word) {
  return std::atomic_ref<std::uint64_t>(const_cast<std::uint64_t&>(word)).load(std::memory_order_acquire);
}

// A pid-based name, unlinked again when the test ends.
class TestSegment {
 public:
  explicit TestSegment(const std::string& what) {
    static int counter = 0;
    name_ = "divcam-test-" + std::to_string(getpid()) + "-" + what + "-" + std::to_string(counter++);
  }
  ~TestSegment() { Producer::remove(name_); }
  const std::string& name() const { return name_; }
  std::string path() const { return "/dev/shm/" + name_; }

 private:
  std::string name_;
};

inline ProducerConfig grey_config(std::uint32_t slots, int width, int height) {
  ProducerConfig c;
  c.slots = slots;
  c.width = width;
  c.height = height;
  c.format = image::PixelFormat::GREY;
  return c;
}

// Publishes the pattern frame for the next sequence (pattern.h).
inline std::uint64_t publish_pattern(Producer& producer) {
  const SlotWriter slot = producer.begin_frame();
  fill_pattern(slot.pixels, slot.capacity, slot.sequence);
  const std::uint64_t s = slot.sequence;
  return producer.commit_frame({pattern_capture_ns(s), s + 1000, pattern_alpha(s), 0, pattern_geometry(s)},
                               pattern_measurement(s));
}

// Whether a frame read back is the pattern frame of its sequence in every field.
inline ::testing::AssertionResult is_pattern_frame(const divcam_shm_frame& f,
                                                   std::span<const std::uint8_t> pixels) {
  const std::uint64_t s = f.sequence;
  const divcam_shm_measurement m = pattern_measurement(s);
  if (std::memcmp(&m, &f.measurement, sizeof m) != 0)
    return ::testing::AssertionFailure() << "measurement of frame " << s << " differs";
  const divcam_shm_geometry g = pattern_geometry(s);
  if (std::memcmp(&g, &f.geometry, sizeof g) != 0)
    return ::testing::AssertionFailure() << "geometry of frame " << s << " differs";
  if (f.alpha != pattern_alpha(s) || f.capture_ns != pattern_capture_ns(s) ||
      f.source_sequence != s + 1000)
    return ::testing::AssertionFailure() << "metadata of frame " << s << " differs";
  if (pixels.size() != f.pixel_bytes)
    return ::testing::AssertionFailure() << "frame " << s << " has " << pixels.size()
                                         << " pixel bytes, its record says " << f.pixel_bytes;
  if (const std::size_t e = pattern_errors(pixels.data(), pixels.size(), s))
    return ::testing::AssertionFailure() << e << " pixel words of frame " << s << " are foreign";
  return ::testing::AssertionSuccess();
}

// A header as a producer of `slots` GREY slots of `capacity` pixel bytes (one row) would
// write it, for tests that craft segments themselves to play a crashed, stuck or hostile
// producer and then change single fields.
inline divcam_shm_header crafted_header(std::uint32_t slots, std::uint64_t capacity) {
  divcam_shm_header h{};
  h.magic = DIVCAM_SHM_MAGIC;
  h.abi_version = DIVCAM_SHM_ABI_VERSION;
  h.header_size = DIVCAM_SHM_HEADER_SIZE;
  h.slot_header_size = DIVCAM_SHM_SLOT_HEADER_SIZE;
  h.slot_count = slots;
  h.slot_size = (256 + capacity + 4095) / 4096 * 4096;
  h.slots_offset = 4096;
  h.segment_size = 4096 + slots * h.slot_size;
  h.pixel_capacity = capacity;
  h.fourcc = image::fourcc(image::PixelFormat::GREY);
  h.width = static_cast<std::uint32_t>(capacity);
  h.height = 1;
  h.stride = static_cast<std::uint32_t>(capacity);
  h.epoch = 1;
  h.state = DIVCAM_SHM_STATE_LIVE;
  return h;
}

// Creates "/NAME" of `size` bytes with `header` at offset 0 and 64-bit `words` at their
// offsets, then gives it `mode`. False (with a test failure) if a step fails.
inline bool write_segment(const std::string& name, const divcam_shm_header& header,
                          std::uint64_t size,
                          std::vector<std::pair<std::uint64_t, std::uint64_t>> words = {},
                          mode_t mode = 0600) {
  const int fd = shm_open(("/" + name).c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
  if (fd < 0) {
    ADD_FAILURE() << "cannot create /" << name << ": " << std::strerror(errno);
    return false;
  }
  bool ok = ftruncate(fd, static_cast<off_t>(size)) == 0;
  const std::size_t head = std::min<std::uint64_t>(size, sizeof header);
  ok = ok && pwrite(fd, &header, head, 0) == static_cast<ssize_t>(head);
  for (const auto& [offset, value] : words)
    ok = ok && pwrite(fd, &value, sizeof value, static_cast<off_t>(offset)) == sizeof value;
  ok = ok && fchmod(fd, mode) == 0;
  close(fd);
  EXPECT_TRUE(ok) << "writing /" << name;
  return ok;
}

// A segment of two slots whose seqlocks stay odd (`first`, `second`) under `head`: what a
// producer that died in the middle of writing leaves when nothing else commits.
inline bool write_stuck_segment(const std::string& name, std::uint64_t head, std::uint64_t first,
                                std::uint64_t second) {
  const divcam_shm_header h = crafted_header(2, 64);
  return write_segment(name, h, h.segment_size,
                       {{offsetof(divcam_shm_header, head_sequence), head}, {4096, first}, {4096 + h.slot_size, second}});
}

// A pipe end that carries 64-bit words.
class Channel {
 public:
  Channel() = default;
  Channel(int read_fd, int write_fd) : in_(read_fd), out_(write_fd) {}
  void send(std::uint64_t word) const {
    if (write(out_, &word, sizeof word) != sizeof word) _exit(101);
  }
  std::optional<std::uint64_t> receive(std::chrono::milliseconds timeout = 10s) const {
    pollfd p{in_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(timeout.count())) != 1) return std::nullopt;
    std::uint64_t word = 0;
    if (read(in_, &word, sizeof word) != sizeof word) return std::nullopt;
    return word;
  }
  int in() const { return in_; }
  int out() const { return out_; }

 private:
  int in_ = -1;
  int out_ = -1;
};

// A forked child running `body(channel)`; its return value is the exit status. Killed
// and reaped by the destructor if the test has not waited for it.
class Child {
 public:
  template <typename Body>
  explicit Child(Body body) {
    int down[2], up[2];
    if (pipe(down) != 0 || pipe(up) != 0) throw std::runtime_error("pipe failed");
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      close(down[1]);
      close(up[0]);
      int status = 102;
      try {
        status = body(Channel(down[0], up[1]));
      } catch (...) {
        status = 103;
      }
      _exit(status);
    }
    close(down[0]);
    close(up[1]);
    channel_ = Channel(up[0], down[1]);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    close(channel_.in());
    close(channel_.out());
  }

  pid_t pid() const { return pid_; }
  const Channel& channel() const { return channel_; }

  // The wait status once it ended (nullopt if it is still running after `timeout`).
  std::optional<int> wait(std::chrono::milliseconds timeout = 20s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return status;
      }
      std::this_thread::sleep_for(1ms);
    }
    return std::nullopt;
  }
  // Waits until it is stopped by SIGSTOP.
  bool wait_stopped() const {
    int status = 0;
    return waitpid(pid_, &status, WUNTRACED) == pid_ && WIFSTOPPED(status);
  }

 private:
  pid_t pid_ = -1;
  Channel channel_;
};

// Runs a command with its stdout on a pipe the test reads line by line.
class Command {
 public:
  explicit Command(std::vector<std::string> argv, bool capture_stderr = false) {
    int out[2];
    if (pipe(out) != 0) throw std::runtime_error("pipe failed");
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      if (capture_stderr) dup2(out[1], STDERR_FILENO);
      close(out[0]);
      close(out[1]);
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    close(out[1]);
    out_ = fdopen(out[0], "r");
  }
  ~Command() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    fclose(out_);
  }
  std::string line() {
    char buffer[4096];
    if (!fgets(buffer, sizeof buffer, out_)) return {};
    std::string s(buffer);
    if (!s.empty() && s.back() == '\n') s.pop_back();
    return s;
  }
  pid_t pid() const { return pid_; }
  int wait() {
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  // As wait(), but nullopt if it is still running after `timeout` (then killed by the
  // destructor).
  std::optional<int> wait_for(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(1ms);
    }
  }

 private:
  pid_t pid_ = -1;
  FILE* out_ = nullptr;
};

inline bool exited_with(const std::optional<int>& status, int code) {
  return status && WIFEXITED(*status) && WEXITSTATUS(*status) == code;
}

}  // namespace divcam::shm::test
