// Plain loopback sockets for the requests an HTTP client library cannot or
// will not make: malformed heads, chunked bodies, NULs in headers, and slow
// clients that send a request a byte at a time, or stop half-way.
#pragma once

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace gearshift::serve::testing {

// A connected socket to 127.0.0.1:port (-1 when the connection failed).
inline int connect_loopback(int port) {
  const int sock = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (sock < 0) {
    return -1;
  }
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): the sockets API
  if (::connect(sock, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    ::close(sock);
    return -1;
  }
  return sock;
}

inline bool send_all(int sock, const std::string& bytes) {
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::send(sock, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) {
      return false;
    }
    sent += static_cast<std::size_t>(n);
  }
  return true;
}

// What the server sends until it closes the connection, `timeout` passes,
// or (stop_at_json) a whole JSON answer has arrived.
inline std::string receive(int sock, std::chrono::milliseconds timeout, bool stop_at_json = true) {
  std::string answer;
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        give_up - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      break;
    }
    pollfd p{sock, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) {
      break;
    }
    char buffer[4096];
    const ssize_t n = ::recv(sock, buffer, sizeof(buffer), 0);
    if (n <= 0) {
      break;
    }
    answer.append(buffer, static_cast<std::size_t>(n));
    if (stop_at_json && answer.find("\r\n\r\n") != std::string::npos &&
        answer.find("\"ok\"") != std::string::npos && answer.back() == '}') {
      break;
    }
  }
  return answer;
}

// Whether the server has closed `sock` (within `timeout`).
inline bool closed_by_server(int sock, std::chrono::milliseconds timeout) {
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < give_up) {
    pollfd p{sock, POLLIN, 0};
    if (::poll(&p, 1, 20) > 0) {
      char buffer[4096];
      const ssize_t n = ::recv(sock, buffer, sizeof(buffer), MSG_DONTWAIT);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) {
        return true;
      }
    }
  }
  return false;
}

// Sends `request` on a fresh connection; everything the server answers
// until it closes it or 3 s pass.
inline std::string raw_exchange(int port, const std::string& request) {
  const int sock = connect_loopback(port);
  if (sock < 0) {
    return {};
  }
  std::string answer;
  if (send_all(sock, request)) {
    answer = receive(sock, std::chrono::seconds(3));
  }
  ::close(sock);
  return answer;
}

// `count` slow clients: each connects, sends the start of a request, and
// then one more byte of it every `period` (or nothing more, when `period`
// is zero) on a thread of the crowd's own, until stop() or destruction.
// The bytes never complete a request: the head has no end.
class SlowClients {
 public:
  SlowClients(int port, int count, std::chrono::milliseconds period) {
    for (int i = 0; i < count; ++i) {
      const int sock = connect_loopback(port);
      if (sock >= 0 && send_all(sock, "POST /api/disable HTTP/1.1\r\nHost: 127.0.0.1\r\nX-")) {
        sockets_.push_back(sock);
      } else if (sock >= 0) {
        ::close(sock);
      }
    }
    if (period.count() > 0) {
      trickle_ = std::thread([this, period] {
        while (!stop_.load()) {
          for (const int sock : sockets_) {
            (void)::send(sock, "a", 1, MSG_NOSIGNAL | MSG_DONTWAIT);
          }
          const auto next = std::chrono::steady_clock::now() + period;
          while (!stop_.load() && std::chrono::steady_clock::now() < next) {
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
          }
        }
      });
    }
  }
  SlowClients(const SlowClients&) = delete;
  SlowClients& operator=(const SlowClients&) = delete;
  ~SlowClients() {
    stop();
    for (const int sock : sockets_) {
      ::close(sock);
    }
  }

  // Stops trickling (the connections stay open).
  void stop() {
    stop_.store(true);
    if (trickle_.joinable()) {
      trickle_.join();
    }
  }
  std::size_t connected() const noexcept { return sockets_.size(); }
  const std::vector<int>& sockets() const noexcept { return sockets_; }

 private:
  std::vector<int> sockets_;
  std::atomic<bool> stop_{false};
  std::thread trickle_;
};

}  // namespace gearshift::serve::testing
