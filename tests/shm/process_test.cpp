// Producer and consumers in separate processes (fork), holding the daemon to what it
// promises its consumers: every frame in order to a fast one, a stopped or killed one
// holds up nothing and leaves nothing behind, a torn read is always detected, a restart
// is noticed, and a consumer cannot write the segment.
#include <dirent.h>
#include <sys/mman.h>

#include <set>
#include <vector>

#include "support.hpp"

namespace divcam::shm::test {
namespace {

// A consumer child: attaches, says so (0), then reads `frames` frames and reports per
// frame its sequence, missed count and whether it was the intact pattern frame.
int consume(const std::string& name, const Channel& channel, std::uint64_t frames) {
  Consumer consumer = Consumer::attach(name, 10s);
  channel.send(0);
  ReceivedFrame f;
  for (std::uint64_t i = 0; i < frames; ++i) {
    if (!consumer.next(f, 20s)) return 2;
    channel.send(f.frame.sequence);
    channel.send(f.missed);
    channel.send(is_pattern_frame(f.frame, f.pixels) ? 1 : 0);
  }
  return 0;
}

struct Report {
  std::uint64_t sequence, missed, intact;
};

std::optional<Report> receive_report(const Channel& channel) {
  Report r{};
  for (std::uint64_t* word : {&r.sequence, &r.missed, &r.intact}) {
    const auto w = channel.receive();
    if (!w) return std::nullopt;
    *word = *w;
  }
  return r;
}

TEST(ShmProcesses, FastConsumersSeeEveryFrameInOrder) {
  TestSegment segment("fast");
  constexpr std::uint64_t kFrames = 300;
  // 256 slots: a consumer would have to stall for 256 frame periods to lose one.
  Producer p = Producer::create(segment.name(), grey_config(256, 64, 32));
  std::vector<std::unique_ptr<Child>> consumers;
  for (int i = 0; i < 3; ++i)
    consumers.push_back(std::make_unique<Child>(
        [&](const Channel& channel) { return consume(segment.name(), channel, kFrames); }));
  for (auto& c : consumers) ASSERT_EQ(c->channel().receive(), 0u) << "consumer did not attach";
  for (std::uint64_t s = 1; s <= kFrames; ++s) {
    publish_pattern(p);
    std::this_thread::sleep_for(500us);  // pacing, like a camera
  }
  for (auto& c : consumers) {
    for (std::uint64_t s = 1; s <= kFrames; ++s) {
      const auto r = receive_report(c->channel());
      ASSERT_TRUE(r) << "report of frame " << s << " missing";
      EXPECT_EQ(r->sequence, s);
      EXPECT_EQ(r->missed, 0u);
      EXPECT_EQ(r->intact, 1u);
    }
    EXPECT_TRUE(exited_with(c->wait(), 0));
  }
}

// The producer publishes kBurst frames while the consumer is stopped; commit_frame never
// waits for a consumer, so the burst completes, and after SIGCONT the consumer reports
// exactly the frames that fell out of the ring.
TEST(ShmProcesses, AStoppedConsumerDoesNotHoldUpTheProducerAndCountsWhatItMissed) {
  TestSegment segment("stopped");
  constexpr std::uint32_t kSlots = 8;
  constexpr std::uint64_t kBefore = 10, kBurst = 1000;
  Producer p = Producer::create(segment.name(), grey_config(kSlots, 64, 32));
  Child consumer([&](const Channel& channel) {
    return consume(segment.name(), channel, kBefore + kSlots);
  });
  ASSERT_EQ(consumer.channel().receive(), 0u);
  for (std::uint64_t s = 1; s <= kBefore; ++s) {
    publish_pattern(p);
    const auto r = receive_report(consumer.channel());  // lock-step: it has read frame s
    ASSERT_TRUE(r);
    ASSERT_EQ(r->sequence, s);
  }
  kill(consumer.pid(), SIGSTOP);
  ASSERT_TRUE(consumer.wait_stopped());
  for (std::uint64_t i = 0; i < kBurst; ++i) publish_pattern(p);
  EXPECT_EQ(p.header().head_sequence, kBefore + kBurst);
  kill(consumer.pid(), SIGCONT);

  // The ring holds kBefore + kBurst - kSlots + 1 ... kBefore + kBurst.
  const std::uint64_t oldest = kBefore + kBurst - kSlots + 1;
  for (std::uint64_t s = oldest; s < oldest + kSlots; ++s) {
    const auto r = receive_report(consumer.channel());
    ASSERT_TRUE(r);
    EXPECT_EQ(r->sequence, s);
    EXPECT_EQ(r->missed, s == oldest ? oldest - kBefore - 1 : 0u);
    EXPECT_EQ(r->intact, 1u);
  }
  EXPECT_TRUE(exited_with(consumer.wait(), 0));
}

// The objects in /dev/shm, except the segments of tests running in parallel.
std::set<std::string> shm_objects() {
  const std::string ours = "divcam-test-" + std::to_string(getpid()) + "-";
  std::set<std::string> names;
  if (DIR* d = opendir("/dev/shm")) {
    while (const dirent* e = readdir(d)) {
      const std::string name = e->d_name;
      const bool other_test = name.starts_with("divcam-test-") && !name.starts_with(ours);
      if (!other_test && !name.starts_with("divcam-bench-")) names.insert(name);
    }
    closedir(d);
  }
  return names;
}

std::size_t open_fds() {
  std::size_t n = 0;
  if (DIR* d = opendir("/proc/self/fd")) {
    while (readdir(d)) ++n;
    closedir(d);
  }
  return n;
}

// Consumers killed while waiting, while reading and while stopped leave no object, no
// change in the segment and nothing the producer or a new consumer would notice.
TEST(ShmProcesses, AKilledConsumerLeavesNothingBehind) {
  TestSegment segment("killed");
  Producer p = Producer::create(segment.name(), grey_config(4, 256, 64));
  publish_pattern(p);
  const std::set<std::string> objects_before = shm_objects();
  const std::size_t fds_before = open_fds();

  {
    Child waiting([&](const Channel& channel) {  // blocked in FUTEX_WAIT
      Consumer c = Consumer::attach(segment.name());
      ReceivedFrame f;
      c.next(f, 0ns);
      channel.send(0);
      for (;;) c.next(f, -1ns);
      return 0;
    });
    Child reading([&](const Channel& channel) {  // copying frames in a loop
      Consumer c = Consumer::attach(segment.name());
      ReceivedFrame f;
      channel.send(0);
      for (;;) c.latest(f, 1s);
      return 0;
    });
    Child stopped([&](const Channel& channel) {
      Consumer c = Consumer::attach(segment.name());
      channel.send(0);
      pause();
      return 0;
    });
    for (Child* c : {&waiting, &reading, &stopped}) ASSERT_EQ(c->channel().receive(), 0u);
    kill(stopped.pid(), SIGSTOP);
    ASSERT_TRUE(stopped.wait_stopped());
    for (int i = 0; i < 50; ++i) publish_pattern(p);

    const auto* bytes = reinterpret_cast<const std::uint8_t*>(&p.header());
    const std::vector<std::uint8_t> snapshot(bytes, bytes + p.header().segment_size);
    for (Child* c : {&waiting, &reading, &stopped}) {
      kill(c->pid(), SIGKILL);
      const auto status = c->wait();
      ASSERT_TRUE(status && WIFSIGNALED(*status) && WTERMSIG(*status) == SIGKILL);
    }
    EXPECT_TRUE(std::equal(snapshot.begin(), snapshot.end(), bytes)) << "the segment changed";
  }  // the children's pipes are closed
  EXPECT_EQ(shm_objects(), objects_before);
  EXPECT_EQ(open_fds(), fds_before);

  // The producer goes on, and a new consumer reads the next frame intact.
  Consumer fresh = Consumer::attach(segment.name());
  ReceivedFrame f;
  ASSERT_TRUE(fresh.next(f, 0ns));
  EXPECT_EQ(f.frame.sequence, 51u);
  EXPECT_EQ(publish_pattern(p), 52u);
  ASSERT_TRUE(fresh.next(f, 0ns));
  EXPECT_EQ(f.frame.sequence, 52u);
  EXPECT_TRUE(is_pattern_frame(f.frame, f.pixels));
}

// A producer child rewrites a two-slot ring as fast as it can while this process reads.
// Every frame the consumer returns must be intact (pattern.h detects any mixture), the
// consumer must have discarded torn copies (the race really happened), and a control
// reader without the seqlock check must have seen mixed frames.
TEST(ShmProcesses, TornReadsAreAlwaysDetected) {
  TestSegment segment("torn");
  Child hammer([&](const Channel& channel) {
    Producer p = Producer::create(segment.name(), grey_config(2, 4096, 16));
    channel.send(0);
    for (;;) publish_pattern(p);
    return 0;
  });
  ASSERT_EQ(hammer.channel().receive(), 0u);
  Consumer consumer = Consumer::attach(segment.name());
  const divcam_shm_header& h = consumer.header();
  std::uint64_t verified = 0, corrupt = 0, control_torn = 0, control_reads = 0;
  std::vector<std::uint8_t> raw(h.pixel_capacity);
  ReceivedFrame f;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < deadline &&
         (verified < 3000 || consumer.stats().torn_reads < 10 || control_torn < 10)) {
    ASSERT_TRUE(consumer.next(f, 5s));
    ++verified;
    if (!is_pattern_frame(f.frame, f.pixels)) ++corrupt;
    // Control: the same copy without the seqlock.
    const std::uint64_t head = load_acquire(h.head_sequence);
    const auto* slot = reinterpret_cast<const std::uint8_t*>(&h) + h.slots_offset +
                       ((head - 1) % 2) * h.slot_size;
    std::uint64_t sequence;
    std::memcpy(&sequence, slot + 8, sizeof sequence);
    std::memcpy(raw.data(), slot + 256, raw.size());
    ++control_reads;
    if (pattern_errors(raw.data(), raw.size(), sequence) != 0) ++control_torn;
  }
  EXPECT_EQ(corrupt, 0u) << "of " << verified << " frames";
  EXPECT_GE(verified, 3000u);
  EXPECT_GE(consumer.stats().torn_reads, 10u) << "the test never raced the producer";
  EXPECT_GE(control_torn, 10u) << "of " << control_reads << " unchecked copies";
}

// A producer restart is noticed by consumers in other processes, whichever way the old
// producer ended: killed, exited, or its segment removed.
enum class Ending { Killed, Exited, Removed };

class ShmRestart : public ::testing::TestWithParam<Ending> {};

TEST_P(ShmRestart, ConsumersNoticeTheNewEpochAndReattach) {
  TestSegment segment("restart");
  Child first([&](const Channel& channel) {
    std::optional<Producer> p(Producer::create(segment.name(), grey_config(8, 16, 4)));
    channel.send(p->epoch());
    channel.receive();
    for (int i = 0; i < 5; ++i) publish_pattern(*p);
    channel.send(0);
    channel.receive();  // then the test ends this producer
    if (GetParam() == Ending::Removed) Producer::remove(segment.name());
    if (GetParam() != Ending::Killed) p.reset();
    channel.send(0);
    pause();
    return 0;
  });
  const auto old_epoch = first.channel().receive();
  ASSERT_TRUE(old_epoch);

  // Two consumers; each reports epoch, sequence, missed and reattached for 8 frames.
  auto consumer_body = [&](const Channel& channel) {
    Consumer c = Consumer::attach(segment.name(), 10s);
    channel.send(0);
    ReceivedFrame f;
    for (int i = 0; i < 8; ++i) {
      // Short waits: a removed segment's successor is found when a wait times out.
      for (int wait = 0; !c.next(f, 50ms); ++wait)
        if (wait == 400) return 2;
      channel.send(f.epoch);
      channel.send(f.frame.sequence);
      channel.send(f.missed);
      channel.send(f.reattached ? 1 : 0);
      channel.send(f.frame.width);
    }
    return 0;
  };
  Child consumer_a(consumer_body), consumer_b(consumer_body);
  for (Child* c : {&consumer_a, &consumer_b}) ASSERT_EQ(c->channel().receive(), 0u);
  first.channel().send(0);
  ASSERT_EQ(first.channel().receive(), 0u);  // published 1..5
  first.channel().send(0);
  if (GetParam() == Ending::Killed) {
    kill(first.pid(), SIGKILL);
    ASSERT_TRUE(first.wait());
  } else {
    ASSERT_EQ(first.channel().receive(), 0u);
  }

  Producer second = Producer::create(segment.name(), grey_config(8, 24, 4));  // new format
  ASSERT_NE(second.epoch(), *old_epoch);
  for (int i = 0; i < 3; ++i) publish_pattern(second);

  for (Child* c : {&consumer_a, &consumer_b}) {
    for (std::uint64_t i = 0; i < 8; ++i) {
      std::uint64_t epoch = 0, sequence = 0, missed = 0, reattached = 0, width = 0;
      for (std::uint64_t* w : {&epoch, &sequence, &missed, &reattached, &width}) {
        const auto v = c->channel().receive(20s);
        ASSERT_TRUE(v) << "frame " << i;
        *w = *v;
      }
      const bool old = i < 5;
      EXPECT_EQ(epoch, old ? *old_epoch : second.epoch()) << i;
      EXPECT_EQ(sequence, old ? i + 1 : i - 4) << i;
      EXPECT_EQ(missed, 0u) << i;
      EXPECT_EQ(reattached, i == 5 ? 1u : 0u) << i;
      EXPECT_EQ(width, old ? 16u : 24u) << i;
    }
    EXPECT_TRUE(exited_with(c->wait(), 0));
  }
}

INSTANTIATE_TEST_SUITE_P(Endings, ShmRestart,
                         ::testing::Values(Ending::Killed, Ending::Exited, Ending::Removed),
                         [](const auto& info) {
                           return std::string(info.param == Ending::Killed   ? "Killed"
                                              : info.param == Ending::Exited ? "Exited"
                                                                             : "Removed");
                         });

// The consumer's mapping is PROT_READ of an O_RDONLY descriptor: a write faults, and the
// mapping cannot be made writable.
TEST(ShmProcesses, AConsumerCannotWriteTheSegment) {
  TestSegment segment("readonly");
  Producer p = Producer::create(segment.name(), grey_config(2, 64, 4));
  publish_pattern(p);
  for (const std::size_t offset : {std::size_t{0}, std::size_t{136}, std::size_t{4096 + 256}}) {
    Child writer([&](const Channel& channel) {
      Consumer c = Consumer::attach(segment.name());
      signal(SIGSEGV, SIG_DFL);  // not a sanitizer's handler: let the kernel's signal show
      channel.send(0);
      auto* byte = const_cast<volatile std::uint8_t*>(
          reinterpret_cast<const volatile std::uint8_t*>(&c.header()) + offset);
      *byte = 0xFF;
      return 0;  // not reached
    });
    ASSERT_EQ(writer.channel().receive(), 0u);
    const auto status = writer.wait();
    ASSERT_TRUE(status);
    EXPECT_TRUE(WIFSIGNALED(*status) && WTERMSIG(*status) == SIGSEGV) << "offset " << offset;
  }
  Consumer c = Consumer::attach(segment.name());
  void* page = const_cast<divcam_shm_header*>(&c.header());
  EXPECT_NE(mprotect(page, 4096, PROT_READ | PROT_WRITE), 0);
  EXPECT_EQ(errno, EACCES);
  ReceivedFrame f;
  ASSERT_TRUE(c.next(f, 0ns));
  EXPECT_TRUE(is_pattern_frame(f.frame, f.pixels));  // nothing was changed
  EXPECT_EQ(f.frame.sequence, 1u);
}

}  // namespace
}  // namespace divcam::shm::test
