// The C consumer (include/divcam/shm/consumer.h), as a C99 program in another process.
#include "divcam/shm/consumer.h"
#include "support.hpp"

namespace divcam::shm::test {
namespace {

TEST(ShmCApi, ACProgramReadsEveryFrameWithItsMeasurement) {
  TestSegment segment("c");
  Producer p = Producer::create(segment.name(), grey_config(64, 128, 8));
  Command consumer({SHM_C_CONSUMER, segment.name(), "40", "10000"});
  ASSERT_EQ(consumer.line(), "attached");
  for (std::uint64_t s = 1; s <= 40; ++s) {
    publish_pattern(p);
    std::this_thread::sleep_for(200us);
  }
  for (std::uint64_t s = 1; s <= 40; ++s) EXPECT_EQ(consumer.line(), std::to_string(s) + " 0 0 1");
  EXPECT_EQ(consumer.wait(), 0);
}

TEST(ShmCApi, ACProgramCountsMissedFramesAndTimesOut) {
  TestSegment segment("c-missed");
  Producer p = Producer::create(segment.name(), grey_config(4, 128, 8));
  for (int i = 0; i < 3; ++i) publish_pattern(p);
  Command consumer({SHM_C_CONSUMER, segment.name(), "6", "300"});
  ASSERT_EQ(consumer.line(), "attached");
  EXPECT_EQ(consumer.line(), "3 0 0 1");  // the newest frame at attach
  kill(consumer.pid(), SIGSTOP);
  int status = 0;
  ASSERT_EQ(waitpid(consumer.pid(), &status, WUNTRACED), consumer.pid());
  for (int i = 0; i < 10; ++i) publish_pattern(p);  // 4..13, the ring keeps 10..13
  kill(consumer.pid(), SIGCONT);
  EXPECT_EQ(consumer.line(), "10 6 0 1");
  for (int s = 11; s <= 13; ++s) EXPECT_EQ(consumer.line(), std::to_string(s) + " 0 0 1");
  EXPECT_EQ(consumer.line(), "timeout");  // a sixth frame never comes
  EXPECT_EQ(consumer.wait(), 2);
}

TEST(ShmCApi, ErrorsAreReportedNotThrown) {
  char error[256] = "";
  EXPECT_EQ(divcam_shm_attach("divcam-test-absent-c-api", 0, error, sizeof error), nullptr);
  EXPECT_NE(std::string(error).find("does not exist"), std::string::npos) << error;
  EXPECT_EQ(divcam_shm_attach(nullptr, 0, error, sizeof error), nullptr);
  EXPECT_NE(std::string(error).find("NULL"), std::string::npos) << error;
  EXPECT_EQ(divcam_shm_attach("a/b", 0, nullptr, 0), nullptr);

  TestSegment segment("c-errors");
  Producer p = Producer::create(segment.name(), grey_config(4, 16, 4));
  divcam_shm_consumer* c = divcam_shm_attach(segment.name().c_str(), 0, error, sizeof error);
  ASSERT_NE(c, nullptr) << error;
  EXPECT_EQ(divcam_shm_producer_alive(c), 1);
  EXPECT_EQ(divcam_shm_header_of(c)->width, 16u);
  divcam_shm_read r;
  EXPECT_EQ(divcam_shm_next(c, 0, &r, nullptr, 0), DIVCAM_SHM_TIMEOUT);
  EXPECT_EQ(divcam_shm_next(c, 0, &r, nullptr, 16), DIVCAM_SHM_ERROR);
  EXPECT_NE(std::string(divcam_shm_error(c)).find("pixels is NULL"), std::string::npos);
  publish_pattern(p);
  EXPECT_EQ(divcam_shm_latest(c, 0, &r, nullptr, 0), DIVCAM_SHM_OK);
  EXPECT_EQ(r.frame.sequence, 1u);
  EXPECT_EQ(r.frame.pixel_bytes, 64u);
  divcam_shm_detach(c);
}

}  // namespace
}  // namespace divcam::shm::test
