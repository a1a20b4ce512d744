// The producer: the header it writes (shm_abi.h, docs/shm-protocol.md), its checks, the
// segment's permissions, ownership and lifetime.
#include <fcntl.h>
#include <grp.h>
#include <sys/mman.h>
#include <sys/stat.h>

#include <random>
#include <vector>

#include "divcam/core/error.hpp"
#include "divcam/image/pixel_format.hpp"
#include "support.hpp"

namespace divcam::shm::test {
namespace {

struct stat stat_of(const TestSegment& segment) {
  struct stat st{};
  EXPECT_EQ(stat(segment.path().c_str(), &st), 0) << segment.path();
  return st;
}

TEST(ShmProducer, HeaderDescribesTheLayoutForRandomConfigs) {
  std::mt19937 rng(8);
  const image::PixelFormat formats[] = {image::PixelFormat::GREY, image::PixelFormat::YUYV,
                                        image::PixelFormat::NV12, image::PixelFormat::BGR24};
  for (int i = 0; i < 40; ++i) {
    TestSegment segment("layout");
    ProducerConfig c;
    c.slots = std::uniform_int_distribution<std::uint32_t>(2, 12)(rng);
    c.width = 2 * std::uniform_int_distribution<int>(1, 400)(rng);
    c.height = 2 * std::uniform_int_distribution<int>(1, 300)(rng);
    c.format = formats[i % 4];
    const std::size_t min_stride = image::min_stride(c.format, c.width);
    c.stride = i % 3 == 0 ? 0 : min_stride + std::uniform_int_distribution<std::size_t>(0, 64)(rng);
    const std::int64_t before = clock_ns(CLOCK_REALTIME);
    Producer p = Producer::create(segment.name(), c);
    const divcam_shm_header& h = p.header();
    const std::size_t stride = c.stride == 0 ? min_stride : c.stride;
    const std::uint64_t frame = image::frame_bytes(c.format, c.width, c.height, stride);

    EXPECT_EQ(h.magic, DIVCAM_SHM_MAGIC);
    EXPECT_EQ(std::memcmp(&h.magic, "DIVCSHM1", 8), 0);  // little-endian bytes
    EXPECT_EQ(h.abi_version, 2u);
    EXPECT_EQ(h.header_size, 4096u);
    EXPECT_EQ(h.slot_header_size, 256u);
    EXPECT_EQ(h.slot_count, c.slots);
    EXPECT_EQ(h.pixel_capacity, frame);
    EXPECT_EQ(h.slot_size % 4096, 0u);
    EXPECT_GE(h.slot_size, 256 + frame);
    EXPECT_LT(h.slot_size, 256 + frame + 4096);
    EXPECT_EQ(h.slots_offset, 4096u);
    EXPECT_EQ(h.segment_size, 4096 + c.slots * h.slot_size);
    EXPECT_EQ(static_cast<std::uint64_t>(stat_of(segment).st_size), h.segment_size);
    EXPECT_EQ(h.fourcc, image::fourcc(c.format));
    EXPECT_EQ(h.width, static_cast<std::uint32_t>(c.width));
    EXPECT_EQ(h.height, static_cast<std::uint32_t>(c.height));
    EXPECT_EQ(h.stride, stride);
    EXPECT_EQ(h.producer_pid, getpid());
    EXPECT_EQ(h.state, DIVCAM_SHM_STATE_LIVE);
    EXPECT_EQ(h.head_sequence, 0u);
    EXPECT_GE(static_cast<std::int64_t>(h.epoch), before);
    EXPECT_EQ(p.epoch(), h.epoch);
  }
}

TEST(ShmProducer, RejectsBadConfigsWithTheReason) {
  TestSegment segment("bad");
  struct Case {
    ProducerConfig config;
    const char* message;
  };
  auto with = [](auto change) {
    ProducerConfig c = grey_config(4, 64, 48);
    change(c);
    return c;
  };
  const std::vector<Case> cases = {
      {with([](auto& c) { c.slots = 0; }), "slots = 0, allowed 2 to 1024"},
      {with([](auto& c) { c.slots = 1; }), "slots = 1, allowed 2 to 1024"},
      {with([](auto& c) { c.slots = 5000; }), "slots = 5000"},
      {with([](auto& c) { c.width = 0; }), "frame size 0x48"},
      {with([](auto& c) { c.height = -3; }), "frame size 64x-3"},
      {with([](auto& c) { c.stride = 63; }), "stride 63 for GREY 64 pixels wide, allowed 64"},
      {with([](auto& c) { c.mode = 0646; }), "mode 0646 is not allowed"},
      // Anyone but the owner who can write could forge frames and steer the producer.
      {with([](auto& c) { c.mode = 0660; }), "mode 0660 is not allowed: permission bits only, "
                                             "owner read+write, and no write access for group or others"},
      {with([](auto& c) { c.mode = 0620; }), "mode 0620 is not allowed"},
      {with([](auto& c) { c.mode = 0662; }), "mode 0662 is not allowed"},
      {with([](auto& c) { c.mode = 0440; }), "mode 0440 is not allowed"},
      {with([](auto& c) { c.mode = 04640; }), "mode 4640 is not allowed"},
      {with([](auto& c) { c.format = image::PixelFormat::MJPEG; }), "needs pixel_capacity"},
      {with([](auto& c) { c.pixel_capacity = 100; }), "pixel_capacity 100 is less than one frame (3072"},
      {with([](auto& c) { c.group = "no-such-group-divcam"; }), "group \"no-such-group-divcam\" does not exist"},
      {with([](auto& c) { c.slots = 1024; c.width = 8000; c.height = 8000; c.format = image::PixelFormat::BGR24; }), "exceed the 64 GiB limit"},
  };
  for (const auto& test : cases) {
    try {
      Producer::create(segment.name(), test.config);
      ADD_FAILURE() << "accepted; expected: " << test.message;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(test.message), std::string::npos) << e.what();
    }
    struct stat st{};
    EXPECT_NE(stat(segment.path().c_str(), &st), 0) << "a refused config left a segment";
  }
  for (const char* name : {"", "/", "a/b", ".", ".."}) {
    try {
      Producer::create(name, grey_config(4, 64, 48));
      ADD_FAILURE() << "accepted name \"" << name << "\"";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("allowed are 1 to 200 characters"), std::string::npos);
    }
  }
}

// The segment's mode and group are what the config says, whatever the umask is.
TEST(ShmProducer, ModeAndGroupAreAsConfigured) {
  std::vector<gid_t> groups(256);
  const int count = getgroups(256, groups.data());
  ASSERT_GE(count, 0);
  groups.resize(static_cast<std::size_t>(count));
  groups.push_back(getegid());
  const mode_t old_umask = umask(077);
  for (const gid_t gid : groups) {
    const ::group* g = getgrgid(gid);
    ASSERT_NE(g, nullptr) << "gid " << gid << " has no name";
    for (const mode_t mode : {0600, 0640, 0644, 0604}) {
      TestSegment segment("mode");
      ProducerConfig c = grey_config(2, 16, 16);
      c.mode = mode;
      c.group = g->gr_name;
      Producer p = Producer::create(segment.name(), c);
      const struct stat st = stat_of(segment);
      EXPECT_EQ(st.st_mode & 07777, mode) << std::oct << mode;
      EXPECT_EQ(st.st_gid, gid) << g->gr_name;
      EXPECT_EQ(st.st_uid, geteuid());
    }
  }
  umask(old_umask);
}

TEST(ShmProducer, ASecondProducerOfALiveSegmentIsRefusedWithItsPid) {
  TestSegment segment("live");
  Producer first = Producer::create(segment.name(), grey_config(2, 16, 16));
  try {
    Producer::create(segment.name(), grey_config(2, 16, 16));
    FAIL() << "a second producer was allowed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("in use by a running producer (pid " +
                                         std::to_string(getpid()) + ")"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(first.header().state, DIVCAM_SHM_STATE_LIVE);  // untouched
}

TEST(ShmProducer, TakesOverTheSegmentOfAKilledProducer) {
  TestSegment segment("stale");
  Child dead([&](const Channel& channel) {
    Producer p = Producer::create(segment.name(), grey_config(4, 32, 8));
    for (int i = 0; i < 3; ++i) publish_pattern(p);
    channel.send(p.epoch());
    pause();
    return 0;
  });
  const auto old_epoch = dead.channel().receive();
  ASSERT_TRUE(old_epoch);
  kill(dead.pid(), SIGKILL);
  ASSERT_TRUE(dead.wait());
  const ino_t old_inode = stat_of(segment).st_ino;

  Producer p = Producer::create(segment.name(), grey_config(4, 32, 8));
  EXPECT_GT(p.epoch(), *old_epoch);
  EXPECT_EQ(p.header().head_sequence, 0u);
  EXPECT_EQ(p.header().producer_pid, getpid());
  EXPECT_NE(stat_of(segment).st_ino, old_inode);
}

// Only a divcam segment of this user's (magic, ABI version, writable by nobody else)
// whose producer is gone is replaced; anything else in the way stays as it is and is
// named: each case below is an object that a takeover must not replace or misreport.
TEST(ShmProducer, TakeoverRefusesWhatIsNotAVerifiablyDeadSegmentOfItsOwn) {
  struct Case {
    const char* what;
    std::vector<std::uint8_t> bytes;
    mode_t mode;
    bool locked;  // by another process, as a live producer holds its segment
    const char* message;
  };
  auto header_bytes = [](divcam_shm_header h) {
    std::vector<std::uint8_t> bytes(h.segment_size);
    std::memcpy(bytes.data(), &h, sizeof h);
    return bytes;
  };
  divcam_shm_header other_abi = crafted_header(2, 64);
  other_abi.abi_version = 1;
  divcam_shm_header squatted = crafted_header(2, 64);
  squatted.producer_pid = 4242;
  const std::vector<Case> cases = {
      {"empty", {}, 0600, false, "is not a divcam segment (0 bytes, less than a header)"},
      {"small", std::vector<std::uint8_t>(100, 'x'), 0600, false, "(100 bytes, less than a header)"},
      {"zeros", std::vector<std::uint8_t>(8192, 0), 0600, false, "is not a divcam segment (no magic"},
      {"junk", std::vector<std::uint8_t>(8192, 'x'), 0600, false, "is not a divcam segment (wrong magic)"},
      {"abi", header_bytes(other_abi), 0600, false, "is a divcam segment of ABI version 1, not 2"},
      // Anyone may have written a world-writable object, its pid and its lock included.
      {"squat", header_bytes(squatted), 0666, true, "is writable by group or others (mode 0666)"},
  };
  for (const auto& test : cases) {
    TestSegment segment(test.what);
    const std::string object = "/" + segment.name();
    const int fd = shm_open(object.c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(write(fd, test.bytes.data(), test.bytes.size()), static_cast<ssize_t>(test.bytes.size()));
    ASSERT_EQ(fchmod(fd, test.mode), 0);
    close(fd);
    std::optional<Child> holder;
    if (test.locked) {
      holder.emplace([&](const Channel& channel) {
        const int held = shm_open(object.c_str(), O_RDWR, 0);
        flock l{};
        l.l_type = F_WRLCK;
        l.l_whence = SEEK_SET;
        if (held < 0 || fcntl(held, F_OFD_SETLK, &l) != 0) return 1;
        channel.send(0);
        pause();
        return 0;
      });
      ASSERT_EQ(holder->channel().receive(), 0u) << test.what;
    }
    const struct stat before = stat_of(segment);
    try {
      Producer::create(segment.name(), grey_config(2, 16, 16));
      ADD_FAILURE() << test.what << " was replaced";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("shared memory " + object + " exists and "), std::string::npos) << m;
      EXPECT_NE(m.find(test.message), std::string::npos) << test.what << ": " << m;
      EXPECT_NE(m.find("remove it (rm /dev/shm" + object + ")"), std::string::npos) << m;
      EXPECT_EQ(m.find("in use by a running producer"), std::string::npos) << m;
    }
    const struct stat after = stat_of(segment);
    EXPECT_EQ(after.st_ino, before.st_ino) << test.what << " was unlinked";
    EXPECT_EQ(after.st_size, before.st_size) << test.what << " was resized";
    EXPECT_EQ(after.st_mode, before.st_mode) << test.what;
  }
}

// Root can open anything, so ownership must be checked, not left to the permissions.
TEST(ShmProducer, TakeoverRefusesTheDeadSegmentOfAnotherUser) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to give a segment to another uid";
  TestSegment segment("other-user");
  { Producer p = Producer::create(segment.name(), grey_config(2, 16, 16)); }  // exited
  ASSERT_EQ(chown(segment.path().c_str(), 12345, static_cast<gid_t>(-1)), 0);
  const ino_t inode = stat_of(segment).st_ino;
  try {
    Producer::create(segment.name(), grey_config(2, 16, 16));
    FAIL() << "another user's segment was replaced";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("exists and belongs to uid 12345, not to this producer's uid 0"),
              std::string::npos) << e.what();
  }
  EXPECT_EQ(stat_of(segment).st_ino, inode);
}

// Lifetime policy: destruction marks CLOSED but keeps the segment and its frames; only
// Producer::remove unlinks it.
TEST(ShmProducer, DestructionKeepsTheSegmentAndRemoveUnlinksIt) {
  TestSegment segment("lifetime");
  {
    Producer p = Producer::create(segment.name(), grey_config(4, 32, 8));
    for (int i = 0; i < 6; ++i) publish_pattern(p);
  }
  Consumer c = Consumer::attach(segment.name());
  EXPECT_EQ(c.header().state, DIVCAM_SHM_STATE_CLOSED);
  EXPECT_FALSE(c.producer_alive());
  ReceivedFrame f;
  ASSERT_TRUE(c.latest(f, 0ns));
  EXPECT_EQ(f.frame.sequence, 6u);
  EXPECT_TRUE(is_pattern_frame(f.frame, f.pixels));
  Producer::remove(segment.name());
  struct stat st{};
  EXPECT_NE(stat(segment.path().c_str(), &st), 0);
  EXPECT_EQ(c.header().head_sequence, 6u);  // an attached consumer keeps its mapping
  EXPECT_NO_THROW(Producer::remove(segment.name()));  // absent is fine
}

TEST(ShmProducer, CommitChecksItsArguments) {
  TestSegment segment("commit");
  Producer p = Producer::create(segment.name(), grey_config(2, 16, 16));
  EXPECT_THROW(p.commit_frame({}), Error);  // nothing begun
  p.begin_frame();
  FrameMeta too_big;
  too_big.pixel_bytes = 257;
  EXPECT_THROW(p.commit_frame(too_big), Error);
  Measurement m{};
  m.rails_valid = 5;
  EXPECT_THROW(p.commit_frame({}, m), Error);
  EXPECT_EQ(p.commit_frame({}), 1u);  // the frame stayed open through the refusals
  EXPECT_EQ(p.header().head_sequence, 1u);
}

TEST(ShmProducer, BeginFrameHandsOutTheSlotOfTheNextSequence) {
  TestSegment segment("slots");
  Producer p = Producer::create(segment.name(), grey_config(3, 40, 10));
  const auto* base = reinterpret_cast<const std::uint8_t*>(&p.header());
  for (std::uint64_t s = 1; s <= 10; ++s) {
    const SlotWriter w = p.begin_frame();
    EXPECT_EQ(w.sequence, s);
    EXPECT_EQ(w.pixels, base + 4096 + ((s - 1) % 3) * p.header().slot_size + 256);
    EXPECT_EQ(w.stride, 40u);
    EXPECT_EQ(w.capacity, 400u);
    EXPECT_EQ(p.begin_frame().pixels, w.pixels);  // begun again: the same slot
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(w.pixels) % 64, 0u);
    EXPECT_EQ(p.commit_frame({}), s);
  }
}

}  // namespace
}  // namespace divcam::shm::test
