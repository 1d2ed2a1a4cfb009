#include "gearshift/serve/http_server.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <system_error>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include "gearshift/serve/printable.hpp"

namespace gearshift::serve {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kListenBacklog = 128;
// Bytes read from one connection per turn of the loop: every ready
// connection gets its turn before any gets a second.
constexpr std::size_t kReadChunkBytes = std::size_t{16} * 1024;
// New connections taken per turn, so a flood of them cannot keep the loop
// from the ones it has.
constexpr int kAcceptsPerTurn = 64;
// Before closing a connection it has answered, the server shuts its side
// and reads what the client still sends (the rest of a refused body, say)
// for at most this long or this much: closing with unread bytes would reset
// the connection and could destroy the answer before the client has read it.
constexpr auto kLingerTime = std::chrono::milliseconds(2000);
constexpr std::size_t kLingerMaxBytes = std::size_t{2} * 1024 * 1024;
// Out of file descriptors: stop accepting for this long rather than spin.
constexpr auto kAcceptPause = std::chrono::milliseconds(100);
// The loop wakes at least this often (deadlines are checked then too).
constexpr auto kMaxPollWait = std::chrono::milliseconds(1000);
constexpr auto kPollRetryPause = std::chrono::milliseconds(10);

std::string serialize(const HttpResponse& response, bool head_only, bool keep_alive) {
  std::string out =
      fmt::format("HTTP/1.1 {} {}\r\nContent-Type: {}\r\nContent-Length: {}\r\n", response.status,
                  status_text(response.status), response.content_type, response.body.size());
  for (const HttpHeader& header : response.headers) {
    out += header.name;
    out += ": ";
    out += header.value;
    out += "\r\n";
  }
  if (!keep_alive) {
    out += "Connection: close\r\n";
  }
  out += "\r\n";
  if (!head_only) {
    out += response.body;
  }
  return out;
}

void close_quietly(int fd) noexcept {
  if (fd >= 0) {
    (void)::close(fd);
  }
}

}  // namespace

struct HttpServer::Impl {
  enum class Phase : std::uint8_t {
    Reading,   // waiting for (more of) a request
    Parked,    // the request is with the worker
    Writing,   // the answer is going out
    Draining,  // refused: reading what is left before closing
    Closed,
  };

  struct Connection {
    int fd{-1};
    std::uint64_t id{0};
    HttpRequestParser parser;
    Phase phase{Phase::Reading};
    std::string out;
    std::size_t sent{0};
    bool close_after_write{false};
    bool continue_sent{false};
    bool in_request{false};  // bytes of the current request have arrived
    // Answered and reading again, with bytes buffered that may already hold
    // the next (pipelined) request: the loop looks at them next.
    bool pending_advance{false};
    // Accepted, or its last request completed: the eviction order.
    Clock::time_point waiting_since;
    Clock::time_point deadline;  // of the current phase (Parked: none)
    std::size_t drained{0};
    // Of the request with the worker.
    bool head_only{false};
    bool keep_alive{true};

    explicit Connection(HttpLimits limits) : parser(limits) {}
  };

  struct PendingJob {
    std::uint64_t connection{0};
    HttpServer::Job job;
  };

  struct FinishedJob {
    std::uint64_t connection{0};
    HttpResponse response;
  };

  Impl(HttpServerOptions opts, Handler h, ErrorResponder e)
      : options(std::move(opts)), handler(std::move(h)), errors(std::move(e)) {}

  // ---- event thread
  void run();
  void accept_new(Clock::time_point now);
  void evict_one();
  void on_readable(Connection& c, Clock::time_point now);
  void on_writable(Connection& c, Clock::time_point now);
  void advance(Connection& c, Clock::time_point now);
  void dispatch(Connection& c, const HttpRequest& request, Clock::time_point now);
  void answer(Connection& c, const HttpResponse& response, bool head_only, bool keep_alive,
              Clock::time_point now);
  void refuse(Connection& c, int status, std::string_view reason, Clock::time_point now);
  void write_some(Connection& c, Clock::time_point now);
  void expire(Connection& c);
  bool advance_pending(Clock::time_point now);
  void close(Connection& c) noexcept;
  void take_finished_jobs(Clock::time_point now);
  HttpResponse error_response(int status, std::string_view reason) const noexcept;

  // ---- lifecycle (lifecycle_mutex held)
  void listen_locked();

  // ---- worker thread
  void work();
  bool queue_job(std::uint64_t connection, Job job);

  void wake() const noexcept {
    const std::uint64_t one = 1;
    (void)!::write(wake_fd, &one, sizeof(one));
  }

  HttpServerOptions options;
  Handler handler;
  ErrorResponder errors;

  std::mutex lifecycle_mutex;  // start() / stop()
  int listen_fd{-1};
  int wake_fd{-1};
  int bound_port{0};
  std::atomic<bool> stopping{false};
  std::thread event_thread;
  std::thread worker_thread;

  // Event thread only.
  std::vector<std::unique_ptr<Connection>> connections;
  std::uint64_t next_id{1};
  Clock::time_point accept_paused_until{};

  // Shared with the worker.
  std::mutex job_mutex;
  std::condition_variable job_ready;
  std::deque<PendingJob> jobs;
  std::vector<FinishedJob> finished;
  bool job_running{false};
  bool worker_stop{false};
};

HttpResponse HttpServer::Impl::error_response(int status, std::string_view reason) const noexcept {
  try {
    return errors(status, reason);
  } catch (...) {
    HttpResponse response;
    response.status = status;
    response.content_type = "text/plain; charset=utf-8";
    return response;
  }
}

void HttpServer::Impl::run() {
  std::vector<pollfd> fds;
  std::vector<Connection*> polled;
  while (!stopping.load(std::memory_order_acquire)) {
    Clock::time_point now = Clock::now();
    fds.clear();
    polled.clear();
    const bool accepting = now >= accept_paused_until;
    fds.push_back({wake_fd, POLLIN, 0});
    fds.push_back({listen_fd, static_cast<short>(accepting ? POLLIN : 0), 0});
    // Pipelined requests still to look at: poll without waiting.
    Clock::time_point next_deadline = advance_pending(now) ? now : now + kMaxPollWait;
    if (!accepting) {
      next_deadline = std::min(next_deadline, accept_paused_until);
    }
    for (const std::unique_ptr<Connection>& c : connections) {
      if (c->phase == Phase::Closed) {
        continue;
      }
      short events = 0;
      switch (c->phase) {
        case Phase::Reading:
        case Phase::Draining:
          events = POLLIN;
          break;
        case Phase::Writing:
          events = POLLOUT;
          break;
        case Phase::Parked:
        case Phase::Closed:
          break;
      }
      if (c->phase != Phase::Parked) {
        next_deadline = std::min(next_deadline, c->deadline);
      }
      fds.push_back({c->fd, events, 0});
      polled.push_back(c.get());
    }
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(next_deadline - now);
    // Rounded up, so a deadline is not polled for in a busy loop of 0 ms waits.
    const int timeout_ms =
        next_deadline <= now ? 0 : static_cast<int>(std::max<std::int64_t>(0, wait.count() + 1));
    if (::poll(fds.data(), fds.size(), timeout_ms) < 0) {
      // EINTR, or (ENOMEM) the kernel could not poll now: try again soon
      // rather than leave the port unanswered.
      if (errno != EINTR) {
        std::this_thread::sleep_for(kPollRetryPause);
      }
      continue;
    }
    if (stopping.load(std::memory_order_acquire)) {
      break;
    }
    now = Clock::now();
    if ((fds[0].revents & POLLIN) != 0) {
      std::uint64_t count = 0;
      (void)!::read(wake_fd, &count, sizeof(count));
    }
    take_finished_jobs(now);
    for (std::size_t i = 0; i < polled.size(); ++i) {
      Connection& c = *polled[i];
      const short revents = fds[i + 2].revents;
      if (revents == 0 || c.phase == Phase::Closed) {
        continue;
      }
      const bool gone = (revents & POLLNVAL) != 0 ||
                        (c.phase == Phase::Parked && (revents & (POLLERR | POLLHUP)) != 0);
      if (gone) {
        close(c);  // a parked one's answer will find no one
      } else if (c.phase == Phase::Writing && (revents & (POLLOUT | POLLERR | POLLHUP)) != 0) {
        on_writable(c, now);
      } else if ((c.phase == Phase::Reading || c.phase == Phase::Draining) &&
                 (revents & (POLLIN | POLLERR | POLLHUP)) != 0) {
        on_readable(c, now);
      }
    }
    if ((fds[1].revents & POLLIN) != 0) {
      accept_new(now);
    }
    now = Clock::now();
    for (const std::unique_ptr<Connection>& c : connections) {
      if (c->phase != Phase::Closed && c->phase != Phase::Parked && now >= c->deadline) {
        expire(*c);
      }
    }
    connections.erase(std::remove_if(connections.begin(), connections.end(),
                                     [](const std::unique_ptr<Connection>& c) {
                                       return c->phase == Phase::Closed;
                                     }),
                      connections.end());
  }
  for (const std::unique_ptr<Connection>& c : connections) {
    close(*c);
  }
  connections.clear();
}

void HttpServer::Impl::accept_new(Clock::time_point now) {
  for (int i = 0; i < kAcceptsPerTurn; ++i) {
    const int fd = ::accept4(listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EMFILE || errno == ENFILE || errno == ENOBUFS || errno == ENOMEM) {
        accept_paused_until = now + kAcceptPause;
      }
      return;  // EAGAIN: none left; a connection that failed on the way: the next
    }
    const std::size_t open = static_cast<std::size_t>(std::count_if(
        connections.begin(), connections.end(),
        [](const std::unique_ptr<Connection>& c) { return c->phase != Phase::Closed; }));
    if (open >= options.max_connections) {
      evict_one();
    }
    const int yes = 1;
    (void)::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof(yes));
    auto c = std::make_unique<Connection>(options.limits);
    c->fd = fd;
    c->id = next_id++;
    c->waiting_since = now;
    c->deadline = now + options.idle_timeout;
    connections.push_back(std::move(c));
  }
}

// Closes the connection that has gone longest without completing a request
// (refused ones still draining first); never one whose request is with the
// worker (the queue bounds those).
void HttpServer::Impl::evict_one() {
  Connection* victim = nullptr;
  for (const std::unique_ptr<Connection>& c : connections) {
    if (c->phase == Phase::Closed || c->phase == Phase::Parked) {
      continue;
    }
    if (victim == nullptr) {
      victim = c.get();
      continue;
    }
    const bool draining = c->phase == Phase::Draining;
    const bool victim_draining = victim->phase == Phase::Draining;
    if ((draining && !victim_draining) ||
        (draining == victim_draining && c->waiting_since < victim->waiting_since)) {
      victim = c.get();
    }
  }
  if (victim != nullptr) {
    close(*victim);
  }
}

void HttpServer::Impl::on_readable(Connection& c, Clock::time_point now) {
  std::array<char, kReadChunkBytes> buffer{};
  const ssize_t n = ::recv(c.fd, buffer.data(), buffer.size(), MSG_DONTWAIT);
  if (n < 0) {
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      close(c);
    }
    return;
  }
  if (n == 0) {
    close(c);  // the client is gone (or done, when draining)
    return;
  }
  if (c.phase == Phase::Draining) {
    c.drained += static_cast<std::size_t>(n);
    if (c.drained > kLingerMaxBytes) {
      close(c);
    }
    return;
  }
  (void)c.parser.feed(std::string_view(buffer.data(), static_cast<std::size_t>(n)));
  advance(c, now);
}

// Acts on what the parser has: a complete request, a refusal, or a request
// under way (its deadline starts with its first byte).
void HttpServer::Impl::advance(Connection& c, Clock::time_point now) {
  switch (c.parser.status()) {
    case HttpRequestParser::Status::Failed: {
      const HttpError& error = c.parser.error();
      refuse(c, error.status, error.reason, now);
      return;
    }
    case HttpRequestParser::Status::Complete: {
      const HttpRequest request = c.parser.take();
      c.in_request = false;
      c.continue_sent = false;
      c.waiting_since = now;
      dispatch(c, request, now);
      return;
    }
    case HttpRequestParser::Status::NeedMore:
      break;
  }
  if (c.parser.in_request() && !c.in_request) {
    c.in_request = true;
    c.deadline = now + options.request_timeout;
  }
  if (c.parser.awaits_continue() && !c.continue_sent) {
    // Best effort: nothing else is being written now; a client that gets
    // no 100 sends its body after a pause of its own anyway.
    constexpr std::string_view kContinue = "HTTP/1.1 100 Continue\r\n\r\n";
    (void)::send(c.fd, kContinue.data(), kContinue.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    c.continue_sent = true;
  }
}

void HttpServer::Impl::dispatch(Connection& c, const HttpRequest& request, Clock::time_point now) {
  const bool head_only = request.method == "HEAD";
  const bool keep_alive = request.keep_alive();
  Reply reply;
  try {
    reply = handler(request);
  } catch (const std::exception& e) {
    reply = error_response(500, "internal error: " + printable(e.what(), 200));
  } catch (...) {
    reply = error_response(500, "internal error: unknown exception");
  }
  if (auto* response = std::get_if<HttpResponse>(&reply)) {
    answer(c, *response, head_only, keep_alive, now);
    return;
  }
  c.head_only = head_only;
  c.keep_alive = keep_alive;
  if (!queue_job(c.id, std::move(std::get<Job>(reply)))) {
    HttpResponse busy =
        error_response(503, "busy: an earlier gearbox or stability change is still being made");
    busy.headers.push_back({"Retry-After", "1"});
    answer(c, busy, head_only, keep_alive, now);
    return;
  }
  c.phase = Phase::Parked;
}

void HttpServer::Impl::answer(Connection& c, const HttpResponse& response, bool head_only,
                              bool keep_alive, Clock::time_point now) {
  c.out = serialize(response, head_only, keep_alive);
  c.sent = 0;
  c.close_after_write = !keep_alive;
  c.phase = Phase::Writing;
  c.deadline = now + options.write_timeout;
  write_some(c, now);
}

// A request the server refuses by itself: answered, then the connection is
// closed (its bytes cannot be trusted to frame another request).
void HttpServer::Impl::refuse(Connection& c, int status, std::string_view reason,
                              Clock::time_point now) {
  answer(c, error_response(status, reason), false, false, now);
}

void HttpServer::Impl::on_writable(Connection& c, Clock::time_point now) { write_some(c, now); }

void HttpServer::Impl::write_some(Connection& c, Clock::time_point now) {
  while (c.sent < c.out.size()) {
    const ssize_t n =
        ::send(c.fd, c.out.data() + c.sent, c.out.size() - c.sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
        return;  // POLLOUT says when to go on
      }
      close(c);
      return;
    }
    c.sent += static_cast<std::size_t>(n);
  }
  c.out.clear();
  c.sent = 0;
  if (c.close_after_write) {
    if (::shutdown(c.fd, SHUT_WR) == 0) {
      c.phase = Phase::Draining;
      c.deadline = now + kLingerTime;
      return;
    }
    close(c);
    return;
  }
  c.phase = Phase::Reading;
  c.deadline = now + options.idle_timeout;
  // Not advanced from here: a chain of pipelined requests answered at once
  // would recurse once per request.
  c.pending_advance = c.parser.buffered_bytes() > 0;
}

// Looks at the buffered bytes of connections that have just been answered,
// a few requests each per turn (fair to the others); true when some are
// left for the next turn.
bool HttpServer::Impl::advance_pending(Clock::time_point now) {
  constexpr int kRequestsPerTurn = 16;
  bool left = false;
  for (const std::unique_ptr<Connection>& c : connections) {
    for (int i = 0; i < kRequestsPerTurn && c->pending_advance && c->phase == Phase::Reading; ++i) {
      c->pending_advance = false;
      advance(*c, now);
    }
    left = left || (c->pending_advance && c->phase == Phase::Reading);
  }
  return left;
}

void HttpServer::Impl::expire(Connection& c) {
  if (c.phase == Phase::Reading && c.in_request) {
    // One attempt to say why, then closed: a slow client gets no more time.
    const HttpResponse timeout =
        error_response(408, fmt::format("request not complete within {} ms of its first byte",
                                        options.request_timeout.count()));
    const std::string out = serialize(timeout, false, false);
    (void)::send(c.fd, out.data(), out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  }
  close(c);
}

void HttpServer::Impl::close(Connection& c) noexcept {
  if (c.phase == Phase::Closed) {
    return;
  }
  close_quietly(c.fd);
  c.fd = -1;
  c.phase = Phase::Closed;
  c.out.clear();
}

void HttpServer::Impl::take_finished_jobs(Clock::time_point now) {
  std::vector<FinishedJob> done;
  {
    const std::lock_guard<std::mutex> lock(job_mutex);
    done.swap(finished);
  }
  for (FinishedJob& job : done) {
    const auto it = std::find_if(
        connections.begin(), connections.end(),
        [&job](const std::unique_ptr<Connection>& c) { return c->id == job.connection; });
    if (it != connections.end() && (*it)->phase == Phase::Parked) {
      Connection& c = **it;
      answer(c, job.response, c.head_only, c.keep_alive, now);
    }
  }
}

bool HttpServer::Impl::queue_job(std::uint64_t connection, Job job) {
  {
    const std::lock_guard<std::mutex> lock(job_mutex);
    if (jobs.size() + (job_running ? 1U : 0U) >= options.max_jobs) {
      return false;
    }
    jobs.push_back(PendingJob{connection, std::move(job)});
  }
  job_ready.notify_one();
  return true;
}

void HttpServer::Impl::work() {
  std::unique_lock<std::mutex> lock(job_mutex);
  while (true) {
    job_ready.wait(lock, [this] { return worker_stop || !jobs.empty(); });
    if (worker_stop) {
      return;
    }
    PendingJob pending = std::move(jobs.front());
    jobs.pop_front();
    job_running = true;
    lock.unlock();
    HttpResponse response;
    try {
      response = pending.job();
    } catch (const std::exception& e) {
      response = error_response(500, "internal error: " + printable(e.what(), 200));
    } catch (...) {
      response = error_response(500, "internal error: unknown exception");
    }
    lock.lock();
    job_running = false;
    finished.push_back(FinishedJob{pending.connection, std::move(response)});
    wake();
  }
}

HttpServer::HttpServer(HttpServerOptions options, Handler handler, ErrorResponder errors)
    : impl_(std::make_unique<Impl>(std::move(options), std::move(handler), std::move(errors))) {}

HttpServer::~HttpServer() { stop(); }

void HttpServer::listen() {
  Impl& s = *impl_;
  const std::lock_guard<std::mutex> lock(s.lifecycle_mutex);
  s.listen_locked();
}

void HttpServer::Impl::listen_locked() {
  Impl& s = *this;
  if (s.listen_fd >= 0) {
    return;
  }
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;
  addrinfo* found = nullptr;
  const std::string service = std::to_string(s.options.port);
  if (::getaddrinfo(s.options.bind_address.c_str(), service.c_str(), &hints, &found) != 0 ||
      found == nullptr) {
    throw ListenError(0, "address not found");
  }
  int error = 0;
  int fd = -1;
  for (const addrinfo* a = found; a != nullptr; a = a->ai_next) {
    fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      error = errno;
      continue;
    }
    // SO_REUSEADDR: a restart may bind while old connections linger in
    // TIME_WAIT. Not SO_REUSEPORT: a second server of the same user could
    // then bind the same port and take some of its requests.
    const int yes = 1;
    (void)::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    if (::bind(fd, a->ai_addr, a->ai_addrlen) == 0 && ::listen(fd, kListenBacklog) == 0) {
      break;
    }
    error = errno;
    close_quietly(fd);
    fd = -1;
  }
  ::freeaddrinfo(found);
  if (fd < 0) {
    throw ListenError(error, std::error_code(error, std::generic_category()).message());
  }
  sockaddr_storage bound{};
  socklen_t bound_size = sizeof(bound);
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): the sockets API
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &bound_size) != 0) {
    error = errno;
    close_quietly(fd);
    throw ListenError(error, std::error_code(error, std::generic_category()).message());
  }
  // NOLINTBEGIN(cppcoreguidelines-pro-type-reinterpret-cast): the sockets API
  s.bound_port = bound.ss_family == AF_INET6
                     ? ntohs(reinterpret_cast<const sockaddr_in6*>(&bound)->sin6_port)
                     : ntohs(reinterpret_cast<const sockaddr_in*>(&bound)->sin_port);
  // NOLINTEND(cppcoreguidelines-pro-type-reinterpret-cast)
  if (s.wake_fd < 0) {
    s.wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  }
  if (s.wake_fd < 0) {
    error = errno;
    close_quietly(fd);
    throw ListenError(error, std::error_code(error, std::generic_category()).message());
  }
  s.listen_fd = fd;
}

void HttpServer::start() {
  Impl& s = *impl_;
  const std::lock_guard<std::mutex> lock(s.lifecycle_mutex);
  if (s.event_thread.joinable()) {
    return;
  }
  s.listen_locked();
  s.stopping = false;
  {
    const std::lock_guard<std::mutex> jobs_lock(s.job_mutex);
    s.worker_stop = false;
  }
  s.worker_thread = std::thread([&s] { s.work(); });
  s.event_thread = std::thread([&s] { s.run(); });
}

int HttpServer::port() const noexcept { return impl_->bound_port; }

void HttpServer::stop() {
  Impl& s = *impl_;
  const std::lock_guard<std::mutex> lock(s.lifecycle_mutex);
  if (!s.event_thread.joinable()) {
    close_quietly(s.listen_fd);  // listen() without start()
    close_quietly(s.wake_fd);
    s.listen_fd = -1;
    s.wake_fd = -1;
    return;
  }
  s.stopping.store(true, std::memory_order_release);
  s.wake();
  s.event_thread.join();
  {
    const std::lock_guard<std::mutex> jobs_lock(s.job_mutex);
    s.worker_stop = true;
    s.jobs.clear();
    s.finished.clear();
  }
  s.job_ready.notify_all();
  s.worker_thread.join();
  close_quietly(s.listen_fd);
  close_quietly(s.wake_fd);
  s.listen_fd = -1;
  s.wake_fd = -1;
}

}  // namespace gearshift::serve
