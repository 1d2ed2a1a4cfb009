// The event-loop HTTP server (serve/http_server.hpp) with a handler of the
// test's own and short timeouts: deadlines close slow and idle clients, the
// worker's jobs never hold up quick requests, a full queue is 503, the
// connection cap closes the one that has waited longest, pipelined requests
// are answered in order, HEAD gets no body.
#include "gearshift/serve/http_server.hpp"

#include <chrono>
#include <future>
#include <mutex>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "raw_client.hpp"

namespace gearshift::serve {
namespace {

using std::chrono::milliseconds;
using testing::closed_by_server;
using testing::connect_loopback;
using testing::raw_exchange;
using testing::receive;
using testing::send_all;

HttpResponse text(int status, std::string body) {
  HttpResponse response;
  response.status = status;
  response.content_type = "text/plain";
  response.body = std::move(body);
  return response;
}

// A server whose /slow requests run on the worker until release() (or the
// end of the test), everything else answered inline with its path.
class TestServer {
 public:
  explicit TestServer(HttpServerOptions options = quick_options())
      : released_(release_.get_future().share()),
        server_(
            std::move(options),
            [this](const HttpRequest& r) -> HttpServer::Reply {
              if (r.path == "/slow") {
                return HttpServer::Job([released = released_] {
                  released.wait();
                  return text(200, "slow done");
                });
              }
              return text(200, "path " + r.path);
            },
            [](int status, std::string_view reason) { return text(status, std::string(reason)); }) {
    server_.start();
  }
  ~TestServer() {
    release();
    server_.stop();
  }
  TestServer(const TestServer&) = delete;
  TestServer& operator=(const TestServer&) = delete;

  static HttpServerOptions quick_options() {
    HttpServerOptions options;
    options.request_timeout = milliseconds(200);
    options.idle_timeout = milliseconds(300);
    return options;
  }

  void release() {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!released_flag_) {
      released_flag_ = true;
      release_.set_value();
    }
  }
  int port() const { return server_.port(); }

 private:
  std::mutex mutex_;
  bool released_flag_{false};
  std::promise<void> release_;
  std::shared_future<void> released_;
  HttpServer server_;
};

std::string get(const std::string& path, bool close = true) {
  return "GET " + path + " HTTP/1.1\r\nHost: h\r\n" + (close ? "Connection: close\r\n" : "") +
         "\r\n";
}

TEST(HttpServer, ARequestNotCompleteWithinItsDeadlineIsAnswered408AndClosed) {
  TestServer server;
  const int sock = connect_loopback(server.port());
  ASSERT_GE(sock, 0);
  ASSERT_TRUE(send_all(sock, "GET /x HTTP/1.1\r\nHost: h\r\n"));
  const auto started = std::chrono::steady_clock::now();
  const std::string answer = receive(sock, std::chrono::seconds(3), false);
  EXPECT_EQ(answer.rfind("HTTP/1.1 408", 0), 0U) << answer;
  EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(2));
  EXPECT_TRUE(closed_by_server(sock, milliseconds(500)));
  ::close(sock);
}

TEST(HttpServer, AnIdleConnectionIsClosedAfterTheIdleTimeout) {
  TestServer server;
  const int sock = connect_loopback(server.port());
  ASSERT_GE(sock, 0);
  ASSERT_TRUE(send_all(sock, get("/a", false)));
  const std::string answer = receive(sock, milliseconds(1000), false);
  EXPECT_NE(answer.find("path /a"), std::string::npos) << "answered, kept alive: " << answer;
  EXPECT_TRUE(closed_by_server(sock, std::chrono::seconds(2)))
      << "then closed after the idle timeout";
  ::close(sock);
}

TEST(HttpServer, QuickRequestsAreAnsweredWhileAJobWaitsOnTheWorker) {
  TestServer server;
  const int slow = connect_loopback(server.port());
  ASSERT_GE(slow, 0);
  ASSERT_TRUE(send_all(slow, get("/slow")));
  std::this_thread::sleep_for(milliseconds(50));
  EXPECT_NE(raw_exchange(server.port(), get("/quick")).find("path /quick"), std::string::npos)
      << "answered while /slow waits";
  EXPECT_TRUE(receive(slow, milliseconds(300), false).empty())
      << "parked past the request deadline, not timed out";
  server.release();
  const std::string answer = receive(slow, std::chrono::seconds(2), false);
  EXPECT_NE(answer.find("slow done"), std::string::npos) << answer;
  ::close(slow);
}

TEST(HttpServer, AJobBeyondTheQueueIsAnswered503WithARetryAfter) {
  HttpServerOptions options = TestServer::quick_options();
  options.max_jobs = 1;
  TestServer server(options);
  const int first = connect_loopback(server.port());
  ASSERT_GE(first, 0);
  ASSERT_TRUE(send_all(first, get("/slow")));
  std::this_thread::sleep_for(milliseconds(50));
  const std::string busy = raw_exchange(server.port(), get("/slow"));
  EXPECT_EQ(busy.rfind("HTTP/1.1 503", 0), 0U) << busy;
  EXPECT_NE(busy.find("Retry-After: 1"), std::string::npos) << busy;
  server.release();
  EXPECT_NE(receive(first, std::chrono::seconds(2), false).find("slow done"), std::string::npos);
  ::close(first);
}

TEST(HttpServer, PipelinedRequestsAreAnsweredInOrder) {
  TestServer server;
  const int sock = connect_loopback(server.port());
  ASSERT_GE(sock, 0);
  ASSERT_TRUE(send_all(sock, get("/1", false) + get("/2", false) + get("/3")));
  const std::string answer = receive(sock, std::chrono::seconds(2), false);
  const std::size_t one = answer.find("path /1");
  const std::size_t two = answer.find("path /2");
  const std::size_t three = answer.find("path /3");
  ASSERT_NE(three, std::string::npos) << answer;
  EXPECT_LT(one, two);
  EXPECT_LT(two, three);
  ::close(sock);
}

TEST(HttpServer, HeadGetsTheHeadersWithoutTheBody) {
  TestServer server;
  const std::string answer =
      raw_exchange(server.port(), "HEAD /abc HTTP/1.1\r\nHost: h\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(answer.rfind("HTTP/1.1 200", 0), 0U) << answer;
  EXPECT_NE(answer.find("Content-Length: 9\r\n"), std::string::npos) << "of the GET's body";
  EXPECT_EQ(answer.find("path /abc"), std::string::npos) << answer;
}

TEST(HttpServer, AtTheCapTheConnectionThatWaitedLongestIsClosedForANewOne) {
  HttpServerOptions options = TestServer::quick_options();
  options.max_connections = 4;
  options.request_timeout = std::chrono::seconds(10);
  options.idle_timeout = std::chrono::seconds(10);
  TestServer server(options);
  std::vector<int> waiting;
  for (int i = 0; i < 4; ++i) {
    waiting.push_back(connect_loopback(server.port()));
    ASSERT_GE(waiting.back(), 0);
    std::this_thread::sleep_for(milliseconds(20));  // a clear order of arrival
  }
  std::this_thread::sleep_for(milliseconds(100));
  EXPECT_NE(raw_exchange(server.port(), get("/new")).find("path /new"), std::string::npos);
  EXPECT_TRUE(closed_by_server(waiting.front(), milliseconds(500))) << "the oldest made room";
  for (std::size_t i = 1; i < waiting.size(); ++i) {
    EXPECT_FALSE(closed_by_server(waiting[i], milliseconds(50))) << "connection " << i;
  }
  for (const int sock : waiting) {
    ::close(sock);
  }
}

}  // namespace
}  // namespace gearshift::serve
