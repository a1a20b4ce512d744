// The bounded hand-off: frames in order, the oldest dropped (and reported) when full, a
// stall of the consumer shorter than the depth loses nothing, no allocation once warm,
// close wakes both sides.
#include <gtest/gtest.h>

#include <atomic>
#include <set>
#include <thread>

#include "divcam/core/error.hpp"
#include "divcam/daemon/frame_queue.hpp"

namespace divcam::daemon {
namespace {

using namespace std::chrono_literals;

void fill(image::Frame& frame, std::uint64_t sequence) {
  frame.reset(image::PixelFormat::GREY, 64, 48);
  frame.info.sequence = sequence;
}

TEST(FrameQueue, OfDepthOneDeliversTheFreshestFrameAndCountsReplacedOnes) {
  FrameQueue queue(1);
  fill(queue.back(), 1);
  EXPECT_FALSE(queue.post());
  fill(queue.back(), 2);
  EXPECT_TRUE(queue.post());  // frame 1 was never taken: dropped
  ASSERT_TRUE(queue.take(0ms));
  EXPECT_EQ(queue.front().info.sequence, 2u);
  EXPECT_FALSE(queue.take(1ms));  // nothing new
}

TEST(FrameQueue, DeliversInOrderAndDropsTheOldestWhenFull) {
  FrameQueue queue(3);
  int dropped = 0;
  for (std::uint64_t i = 1; i <= 5; ++i) {
    fill(queue.back(), i);
    dropped += queue.post() ? 1 : 0;
  }
  EXPECT_EQ(dropped, 2);  // 1 and 2 were pushed out by 4 and 5
  for (std::uint64_t expected : {3u, 4u, 5u}) {
    ASSERT_TRUE(queue.take(0ms));
    EXPECT_EQ(queue.front().info.sequence, expected);
  }
  EXPECT_FALSE(queue.take(0ms));
}

TEST(FrameQueue, AStallShorterThanTheDepthLosesNoFrame) {
  // The capture side posts every 2 ms; the consumer stops for 5 frame intervals once. The
  // depth leaves room for a busy machine delaying the consumer further.
  FrameQueue queue(32);
  constexpr std::uint64_t kFrames = 100;
  int dropped = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= kFrames; ++i) {
      fill(queue.back(), i);
      dropped += queue.post() ? 1 : 0;
      std::this_thread::sleep_for(2ms);
    }
    queue.close();
  });
  std::uint64_t expected = 1;
  while (queue.take(5s)) {
    EXPECT_EQ(queue.front().info.sequence, expected);
    if (expected == 30) std::this_thread::sleep_for(10ms);
    ++expected;
  }
  producer.join();
  EXPECT_EQ(dropped, 0);
  EXPECT_EQ(expected, kFrames + 1);
}

TEST(FrameQueue, ReusesDepthPlusTwoFramesWithoutAllocating) {
  FrameQueue queue(4);
  std::set<const std::uint8_t*> buffers;
  for (std::uint64_t i = 0; i < 60; ++i) {
    fill(queue.back(), i);
    queue.post();
    if (i % 3 == 0) {  // sometimes behind, sometimes overrun
      ASSERT_TRUE(queue.take(0ms));
      buffers.insert(queue.front().bytes().data());
    }
  }
  while (queue.take(0ms)) buffers.insert(queue.front().bytes().data());
  EXPECT_LE(buffers.size(), queue.depth() + 2);
}

TEST(FrameQueue, RefusesADepthOfZero) { EXPECT_THROW(FrameQueue(0), Error); }

TEST(FrameQueue, CloseWakesAWaitingConsumer) {
  FrameQueue queue(2);
  std::thread closer([&] {
    std::this_thread::sleep_for(20ms);
    queue.close();
  });
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(queue.take(10s));
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
  EXPECT_TRUE(queue.closed());
  closer.join();
}

TEST(FrameQueue, FramesPostedBeforeCloseAreStillDelivered) {
  FrameQueue queue(2);
  fill(queue.back(), 7);
  queue.post();
  fill(queue.back(), 8);
  queue.post();
  queue.close();
  EXPECT_FALSE(queue.closed());
  ASSERT_TRUE(queue.take(0ms));
  EXPECT_EQ(queue.front().info.sequence, 7u);
  ASSERT_TRUE(queue.take(0ms));
  EXPECT_EQ(queue.front().info.sequence, 8u);
  EXPECT_TRUE(queue.closed());
}

TEST(FrameQueue, LosslessPostWaitsForTheConsumerAndDropsNothing) {
  FrameQueue queue(2);
  constexpr std::uint64_t kFrames = 200;
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= kFrames; ++i) {
      fill(queue.back(), i);
      queue.post_when_free();
    }
    queue.close();
  });
  std::uint64_t expected = 1;
  while (queue.take(5s)) {
    EXPECT_EQ(queue.front().info.sequence, expected);
    ++expected;
    if (expected % 50 == 0) std::this_thread::sleep_for(2ms);  // a slow stage now and then
  }
  producer.join();
  EXPECT_EQ(expected, kFrames + 1);
}

TEST(FrameQueue, CloseReleasesABlockedLosslessProducer) {
  FrameQueue queue(1);
  fill(queue.back(), 1);
  queue.post();
  std::atomic<bool> returned{false};
  std::thread producer([&] {
    fill(queue.back(), 2);
    queue.post_when_free();  // blocks: frame 1 is never taken
    returned = true;
  });
  std::this_thread::sleep_for(20ms);
  EXPECT_FALSE(returned) << "post_when_free must wait while the queue is full";
  queue.close();
  const auto deadline = std::chrono::steady_clock::now() + 2s;
  while (!returned && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
  if (!returned) {
    ADD_FAILURE() << "close() must release the waiting producer";
    producer.detach();  // still blocked: joining would hang the test
    return;
  }
  producer.join();
  // The frame queued before close is still delivered, the one posted after is not.
  ASSERT_TRUE(queue.take(0ms));
  EXPECT_EQ(queue.front().info.sequence, 1u);
  EXPECT_FALSE(queue.take(0ms));
  EXPECT_TRUE(queue.closed());
}

}  // namespace
}  // namespace divcam::daemon
