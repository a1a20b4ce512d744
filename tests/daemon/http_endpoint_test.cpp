// The HTTP endpoints answer over a real loopback socket.
#include <gtest/gtest.h>
#include <httplib.h>

#include "divcam/core/error.hpp"
#include "divcam/daemon/http_endpoint.hpp"

namespace divcam::daemon {
namespace {

TEST(HttpEndpoint, ServesMetricsStatusAndSnapshot) {
  std::vector<std::uint8_t> jpeg;
  HttpEndpoint endpoint("127.0.0.1", 0,
                        {[] { return std::string("divcam_frames_published_total 3\n"); },
                         [] { return std::string(R"({"fps":30})"); }, [&] { return jpeg; }});
  ASSERT_GT(endpoint.port(), 0);
  httplib::Client client("127.0.0.1", endpoint.port());

  auto metrics = client.Get("/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_EQ(metrics->status, 200);
  EXPECT_EQ(metrics->body, "divcam_frames_published_total 3\n");

  auto status = client.Get("/status");
  ASSERT_TRUE(status);
  EXPECT_EQ(status->get_header_value("Content-Type"), "application/json");
  EXPECT_EQ(status->body, R"({"fps":30})");

  auto none = client.Get("/snapshot.jpg");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 503);  // nothing published yet

  jpeg = {0xFF, 0xD8, 0xFF, 0xD9};
  auto snapshot = client.Get("/snapshot.jpg");
  ASSERT_TRUE(snapshot);
  EXPECT_EQ(snapshot->status, 200);
  EXPECT_EQ(snapshot->body.size(), 4u);

  EXPECT_EQ(client.Get("/nothing")->status, 404);
}

TEST(HttpEndpoint, ABusyPortIsAClearError) {
  HttpEndpoint first("127.0.0.1", 0, {});
  try {
    HttpEndpoint second("127.0.0.1", first.port(), {});
    FAIL() << "binding a busy port must fail";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot bind"), std::string::npos);
  }
}

}  // namespace
}  // namespace divcam::daemon
