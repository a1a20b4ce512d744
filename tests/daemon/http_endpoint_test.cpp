// The HTTP endpoints answer over a real loopback socket, also to hostile clients.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <thread>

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

using namespace std::chrono_literals;

// A raw client, for requests httplib::Client would not send.
class RawClient {
 public:
  explicit RawClient(int port) : fd_(socket(AF_INET, SOCK_STREAM, 0)) {
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  }
  ~RawClient() { close(fd_); }
  bool send_text(std::string_view text) {
    return ::send(fd_, text.data(), text.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(text.size());
  }
  // Everything until the server closes, or what came within `timeout`.
  std::string receive(std::chrono::milliseconds timeout) {
    std::string out;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      pollfd p{fd_, POLLIN, 0};
      if (left.count() <= 0 || poll(&p, 1, static_cast<int>(left.count())) <= 0) return out;
      char buffer[4096];
      const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
      if (n <= 0) {
        closed_ = true;
        return out;
      }
      out.append(buffer, static_cast<std::size_t>(n));
    }
  }
  bool closed() const { return closed_; }

 private:
  int fd_;
  bool closed_ = false;
};

HttpHandlers counting_handlers() {
  return {[] { return std::string("divcam_frames_published_total 3\n"); }, [] { return std::string("{}"); },
          [] { return std::vector<std::uint8_t>{0xFF, 0xD8, 0xFF, 0xD9}; }};
}

TEST(HttpEndpoint, ServesOnlyGetAndHeadWithoutABody) {
  HttpEndpoint endpoint("127.0.0.1", 0, counting_handlers());
  RawClient post(endpoint.port());
  // A 200 MB upload is announced, never read.
  post.send_text("POST /metrics HTTP/1.1\r\nHost: x\r\nContent-Length: 200000000\r\n\r\n");
  post.send_text(std::string(64 * 1024, 'x'));
  EXPECT_EQ(post.receive(2s).rfind("HTTP/1.1 405 Method Not Allowed\r\nAllow: GET, HEAD\r\n", 0), 0u);

  RawClient body(endpoint.port());
  body.send_text("GET /metrics HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n");
  EXPECT_EQ(body.receive(2s).rfind("HTTP/1.1 413", 0), 0u);

  RawClient head(endpoint.port());
  head.send_text("HEAD /metrics?x=1 HTTP/1.0\r\n\r\n");
  const std::string answer = head.receive(2s);
  EXPECT_EQ(answer.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << answer;
  EXPECT_NE(answer.find("Content-Length: 32\r\n"), std::string::npos) << answer;
  EXPECT_EQ(answer.substr(answer.size() - 4), "\r\n\r\n");  // the headers alone
  EXPECT_TRUE(head.closed());
}

TEST(HttpEndpoint, AnOversizedRequestHeadIsRefused) {
  HttpLimits limits;
  limits.max_request_bytes = 1024;
  HttpEndpoint endpoint("127.0.0.1", 0, counting_handlers(), limits);
  RawClient client(endpoint.port());
  client.send_text("GET /metrics HTTP/1.1\r\nX-Filler: " + std::string(4096, 'a'));
  EXPECT_EQ(client.receive(2s).rfind("HTTP/1.1 431", 0), 0u);
}

TEST(HttpEndpoint, ASlowClientIsCutOffAtTheRequestTimeout) {
  HttpLimits limits;
  limits.request_timeout = 200ms;
  HttpEndpoint endpoint("127.0.0.1", 0, counting_handlers(), limits);
  RawClient slow(endpoint.port());
  slow.send_text("GET /met");
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(slow.receive(3s), "");
  EXPECT_TRUE(slow.closed());
  EXPECT_LT(std::chrono::steady_clock::now() - start, 1s);
}

// More slow clients than connection slots, each trickling a byte: /metrics and /status
// still answer at once, every time.
TEST(HttpEndpoint, MetricsStayReachableUnderASlowClientFlood) {
  HttpLimits limits;
  limits.max_connections = 8;
  HttpEndpoint endpoint("127.0.0.1", 0, counting_handlers(), limits);
  std::vector<std::unique_ptr<RawClient>> flood;
  for (int i = 0; i < 24; ++i) {
    flood.push_back(std::make_unique<RawClient>(endpoint.port()));
    flood.back()->send_text("G");
  }
  httplib::Client client("127.0.0.1", endpoint.port());
  client.set_connection_timeout(1s);
  client.set_read_timeout(1s);
  for (int round = 0; round < 5; ++round) {
    for (auto& slow : flood) slow->send_text("E");
    const auto start = std::chrono::steady_clock::now();
    auto metrics = client.Get("/metrics");
    ASSERT_TRUE(metrics) << "round " << round;
    EXPECT_EQ(metrics->status, 200);
    auto status = client.Get("/status");
    ASSERT_TRUE(status) << "round " << round;
    EXPECT_EQ(status->body, "{}");
    EXPECT_LT(std::chrono::steady_clock::now() - start, 500ms);
  }
}

TEST(HttpEndpoint, ParsesTheRequestLineStrictly) {
  EXPECT_EQ(parse_http_request("GET /status?full=1 HTTP/1.1\r\nHost: a\r\n\r\n").path, "/status");
  EXPECT_EQ(parse_http_request("GET /status HTTP/1.1\r\nContent-Length: 0\r\n\r\n").status, 200);
  EXPECT_EQ(parse_http_request("GET /status HTTP/2.0\r\n\r\n").status, 505);
  EXPECT_EQ(parse_http_request("GET  /status HTTP/1.1\r\n\r\n").status, 400);
  EXPECT_EQ(parse_http_request("GET status HTTP/1.1\r\n\r\n").status, 400);
  EXPECT_EQ(parse_http_request("DELETE /status HTTP/1.1\r\n\r\n").status, 405);
  EXPECT_EQ(parse_http_request("GET / HTTP/1.1\r\ncontent-LENGTH: 5\r\n\r\n").status, 413);
  EXPECT_EQ(parse_http_request("").status, 400);
}

}  // namespace
}  // namespace divcam::daemon
