// Faults from outside the protocol (docs/faults.md): another process writing the
// producer's segment, a full /dev/shm, crafted or stuck segments for the consumers, and
// segments of untrusted owners.
#include <fcntl.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/statvfs.h>

#include <cstddef>
#include <fstream>

#include "divcam/core/error.hpp"
#include "divcam/shm/consumer.h"
#include "support.hpp"

namespace divcam::shm::test {
namespace {

template <typename T>
bool put(int fd, std::size_t offset, T value) {
  return pwrite(fd, &value, sizeof value, static_cast<off_t>(offset)) == sizeof value;
}

// What a group member could do to a segment of mode 0660: rewrite the layout, the frame
// size and the head behind the producer's back. The producer keeps publishing into its
// own layout with its own sequence and size, and the head it writes out puts the
// consumers right again.
TEST(ShmHostile, WritesIntoTheSegmentDoNotSteerTheProducer) {
  TestSegment segment("steer");
  Producer p = Producer::create(segment.name(), grey_config(3, 64, 8));
  Consumer consumer = Consumer::attach(segment.name());
  ASSERT_EQ(publish_pattern(p), 1u);
  ASSERT_EQ(publish_pattern(p), 2u);
  Child writer([&](const Channel&) {
    const int fd = shm_open(("/" + segment.name()).c_str(), O_RDWR, 0);
    const bool ok = fd >= 0 && put(fd, offsetof(divcam_shm_header, slots_offset), std::uint64_t{1} << 40) &&
                    put(fd, offsetof(divcam_shm_header, slot_count), std::uint32_t{0}) &&
                    put(fd, offsetof(divcam_shm_header, slot_size), std::uint64_t{1} << 50) &&
                    put(fd, offsetof(divcam_shm_header, width), std::uint32_t{1} << 30) &&
                    put(fd, offsetof(divcam_shm_header, head_sequence), std::uint64_t{1000000000006});
    return ok ? 0 : 1;
  });
  ASSERT_TRUE(exited_with(writer.wait(), 0));
  ASSERT_EQ(p.header().slots_offset, std::uint64_t{1} << 40);  // the writes landed
  EXPECT_EQ(p.width(), 64);
  EXPECT_EQ(p.height(), 8);

  for (std::uint64_t s = 3; s <= 8; ++s) ASSERT_EQ(publish_pattern(p), s);
  EXPECT_EQ(load_acquire(p.header().head_sequence), 8u);
  ReceivedFrame f;
  std::vector<std::uint64_t> seen;
  while (consumer.next(f, 0ns)) {
    EXPECT_TRUE(is_pattern_frame(f.frame, f.pixels));
    seen.push_back(f.frame.sequence);
  }
  EXPECT_EQ(seen, (std::vector<std::uint64_t>{6, 7, 8}));  // the newest 3, in their slots
}

// This process, alone in a mount namespace with a 1 MiB tmpfs on /dev/shm (unprivileged
// through a user namespace if need be). False if the kernel does not allow it.
bool small_dev_shm() {
  const uid_t uid = geteuid();
  const gid_t gid = getegid();
  if (unshare(CLONE_NEWNS) != 0) {
    if (unshare(CLONE_NEWUSER | CLONE_NEWNS) != 0) return false;
    std::ofstream("/proc/self/setgroups") << "deny";
    std::ofstream("/proc/self/uid_map") << "0 " << uid << " 1";
    std::ofstream("/proc/self/gid_map") << "0 " << gid << " 1";
  }
  return mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) == 0 &&
         mount("tmpfs", "/dev/shm", "tmpfs", 0, "size=1m") == 0;
}

// A full /dev/shm is an error at creation: the pages are reserved up front, since
// otherwise the first write past the free space would be a SIGBUS in the producer.
TEST(ShmHostile, AFullShmFileSystemIsAnErrorNamingTheSizes) {
  TestSegment segment("full");
  Child child([&](const Channel&) {
    if (!small_dev_shm()) return 77;
    struct statvfs fs{};
    if (statvfs("/dev/shm", &fs) != 0) return 78;
    const std::uint64_t free_bytes = std::uint64_t{fs.f_bavail} * fs.f_frsize;
    try {
      // 3 slots of 1024x800 GREY: 4096 + 3 * 823296 = 2473984 bytes.
      Producer p = Producer::create(segment.name(), grey_config(3, 1024, 800));
      for (int i = 0; i < 6; ++i) publish_pattern(p);
      return 10;
    } catch (const Error& e) {
      const std::string m = e.what();
      std::fprintf(stderr, "%s\n", m.c_str());
      if (m.find("shared memory /" + segment.name() + ": needs 2473984 bytes (2.4 MiB)") ==
              std::string::npos ||
          m.find("has " + std::to_string(free_bytes) + " bytes") == std::string::npos ||
          m.find(" free") == std::string::npos)
        return 11;
      struct stat st{};
      return stat(segment.path().c_str(), &st) == 0 ? 12 : 0;  // nothing left behind
    }
  });
  const std::optional<int> status = child.wait();
  ASSERT_TRUE(status);
  if (exited_with(status, 77)) GTEST_SKIP() << "no mount namespace with a small tmpfs here";
  EXPECT_FALSE(WIFSIGNALED(*status)) << "the producer died of signal " << WTERMSIG(*status);
  EXPECT_TRUE(exited_with(status, 0)) << "exit status " << WEXITSTATUS(*status)
                                      << " (10: no error, 11: wrong message, 12: left behind)";
}

std::string attach_error(const std::string& name, const ConsumerOptions& options = {}) {
  try {
    Consumer::attach(name, 0ns, options);
  } catch (const Error& e) {
    return e.what();
  }
  return "attached";
}

// Each header describes slots outside the object, or of no use; in the first, 2^64 - 255
// bytes of pixels wrap an unchecked layout sum to one page per slot, so that copying a
// frame would run off the mapping (bus error).
TEST(ShmHostile, ConsumersRefuseHeadersThatDoNotDescribeTheirObject) {
  struct Case {
    const char* what;
    divcam_shm_header header;
    std::uint64_t size;
    const char* message;
  };
  std::vector<Case> cases;
  auto add = [&](const char* what, auto change, const char* message, std::uint64_t size = 12288) {
    divcam_shm_header h = crafted_header(2, 64);
    change(h);
    cases.push_back({what, h, size, message});
  };
  add("wrapping", [](auto& h) { h.pixel_capacity = ~std::uint64_t{0} - 254; },
      "its pixel capacity of 18446744073709551361 bytes exceeds the object's 12288");
  add("one-slot", [](auto& h) { h.slot_count = 1; h.segment_size = 8192; },
      "it has 1 slots, allowed 2 to 1024", 8192);
  add("many-slots", [](auto& h) { h.slot_count = 2000; }, "it has 2000 slots, allowed 2 to 1024");
  add("offset", [](auto& h) { h.slots_offset = 0; h.segment_size = 8192; }, "its slots start at 0, not at 4096");
  add("slot-size", [](auto& h) { h.slot_size = 2048; h.segment_size = 8192; },
      "its slot layout is inconsistent with slot_count and pixel_capacity");
  add("beyond", [](auto& h) { h.pixel_capacity = 5000; h.slot_size = 8192; h.segment_size = 4096 + 2 * 8192; },
      "its header says 20480 bytes but the object has 12288");
  add("frame-size", [](auto& h) { h.width = 100; h.height = 100; h.stride = 100; },
      "its 100x100 frames do not fit into its pixel capacity of 64 bytes");
  add("stride", [](auto& h) { h.stride = 10; }, "its stride 10 is less than a row of 64 pixels");
  for (const auto& test : cases) {
    TestSegment segment(test.what);
    ASSERT_TRUE(write_segment(segment.name(), test.header, test.size));
    const std::string m = attach_error(segment.name());
    EXPECT_NE(m.find("shared memory /" + segment.name() + ": " + test.message), std::string::npos)
        << test.what << ": " << m;
  }
}

// Two slots whose seqlocks stay odd under a head of 5: every read, whatever its mode,
// ends at its deadline, sleeping rather than spinning (a read that retried without looking
// at its deadline would spin at 100 % CPU; the child bounds that).
TEST(ShmHostile, AStuckSegmentEndsEveryReadAtItsDeadline) {
  TestSegment segment("stuck");
  ASSERT_TRUE(write_stuck_segment(segment.name(), 5, 9, 11));
  Child reader([&](const Channel&) {
    Consumer consumer = Consumer::attach(segment.name());
    for (const auto timeout : {0ms, 100ms}) {
      for (const ReadMode mode : {ReadMode::Next, ReadMode::Latest}) {
        const std::int64_t wall = clock_ns(CLOCK_MONOTONIC);
        const std::int64_t cpu = clock_ns(CLOCK_PROCESS_CPUTIME_ID);
        FrameRecord r;
        if (consumer.read(mode, timeout, r, {})) return 1;
        const std::int64_t waited = clock_ns(CLOCK_MONOTONIC) - wall;
        const std::int64_t used = clock_ns(CLOCK_PROCESS_CPUTIME_ID) - cpu;
        if (waited < std::chrono::nanoseconds(timeout).count()) return 2;
        if (waited > std::chrono::nanoseconds(timeout + 1s).count()) return 3;
        if (used > waited / 2 + 5'000'000) return 4;  // slept, did not spin
      }
    }
    return 0;
  });
  const std::optional<int> status = reader.wait(10s);
  ASSERT_TRUE(status) << "a read went on past its deadline";
  EXPECT_TRUE(exited_with(status, 0)) << "status " << *status
                                      << " (1: a frame, 2: early, 3: late, 4: spun)";
}

TEST(ShmHostile, ConsumersRefuseSegmentsOthersThanTheOwnerMayWrite) {
  TestSegment segment("writable");
  Producer p = Producer::create(segment.name(), grey_config(2, 16, 4));
  ASSERT_EQ(chmod(segment.path().c_str(), 0660), 0);
  EXPECT_NE(attach_error(segment.name(), {.producer_uid = geteuid()})
                .find("/" + segment.name() + " is not trusted: others than its owner may write it (mode 0660)"),
            std::string::npos);
  ASSERT_EQ(chmod(segment.path().c_str(), 0640), 0);
  EXPECT_EQ(attach_error(segment.name()), "attached");
}

// By default a segment must belong to the consumer's own user or root; the user the
// producer runs as is trusted when configured, in the C++, the C and the Python reader.
TEST(ShmHostile, ConsumersTrustOnlyTheirUserRootOrTheConfiguredProducerUid) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to give a segment to another uid";
  TestSegment segment("owner");
  Producer p = Producer::create(segment.name(), grey_config(2, 16, 4));
  publish_pattern(p);
  ASSERT_EQ(chown(segment.path().c_str(), 12345, static_cast<gid_t>(-1)), 0);
  EXPECT_NE(attach_error(segment.name())
                .find("is not trusted: it is owned by uid 12345, not by this user (uid 0), root or "
                      "a configured producer uid"),
            std::string::npos);
  EXPECT_NE(attach_error(segment.name(), {.producer_uid = 4321}).find("or the producer uid 4321"),
            std::string::npos);
  Consumer trusting = Consumer::attach(segment.name(), 0ns, {.producer_uid = 12345});
  ReceivedFrame f;
  ASSERT_TRUE(trusting.next(f, 0ns));
  EXPECT_TRUE(is_pattern_frame(f.frame, f.pixels));

  char error[256] = "";
  EXPECT_EQ(divcam_shm_attach(segment.name().c_str(), 0, error, sizeof error), nullptr);
  EXPECT_NE(std::string(error).find("owned by uid 12345"), std::string::npos) << error;
  divcam_shm_consumer* c = divcam_shm_attach_with_owner(segment.name().c_str(), 0, 12345, error, sizeof error);
  ASSERT_NE(c, nullptr) << error;
  divcam_shm_read r;
  EXPECT_EQ(divcam_shm_next(c, 0, &r, nullptr, 0), DIVCAM_SHM_OK);
  EXPECT_EQ(r.frame.sequence, 1u);
  divcam_shm_detach(c);
}

}  // namespace
}  // namespace divcam::shm::test
