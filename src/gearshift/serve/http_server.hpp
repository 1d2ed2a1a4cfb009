// A small HTTP/1.1 server for the dashboard (docs/dashboard.md): one event
// thread with poll(2) over non-blocking sockets, and one worker thread for
// the few requests that may wait.
//
// No client can hold the server. Every connection has a deadline for the
// whole request (head and body, from its first byte), an idle timeout
// between requests and a deadline for writing its answer; when the cap on
// connections is reached, the one that has gone longest without completing a
// request is closed to admit the new one. Requests are parsed as their bytes
// arrive (serve/http_request.hpp) and answered inline on the event thread, so
// a quick request never waits behind a slow client; a handler that may wait
// hands a job to the worker (a bounded queue: full, the answer is 503), and
// the connection waits parked, without a deadline, for the job's answer.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "gearshift/serve/http_request.hpp"

namespace gearshift::serve {

struct HttpResponse {
  int status{200};
  std::string content_type{"application/json"};
  std::vector<HttpHeader> headers;  // besides Content-Type, Content-Length and Connection
  std::string body;
};

struct HttpServerOptions {
  std::string bind_address{"127.0.0.1"};  // an address or a name of this machine
  int port{0};                            // 0: any free port
  HttpLimits limits;
  // Assumptions, generous for a browser on the same machine or network: a
  // request's head and body arrive within 5 s of its first byte (the page's
  // take well under a millisecond on loopback); an idle kept-alive
  // connection is closed after 5 s (the page asks every 25 ms); an answer
  // (at most a few hundred KiB: the page's assets) is taken within 5 s.
  std::chrono::milliseconds request_timeout{5000};
  std::chrono::milliseconds idle_timeout{5000};
  std::chrono::milliseconds write_timeout{5000};
  // Open connections at most (a browser opens up to 6 per host).
  std::size_t max_connections{256};
  // Jobs waiting for the worker or running on it at most; more: 503.
  std::size_t max_jobs{4};
};

// start() could not listen. `error_number` is the errno of the call that
// failed (0: the address did not resolve).
class ListenError : public std::runtime_error {
 public:
  ListenError(int error_number, const std::string& what)
      : std::runtime_error(what), error_number_(error_number) {}
  int error_number() const noexcept { return error_number_; }

 private:
  int error_number_;
};

class HttpServer {
 public:
  // A job for the worker thread; its result is the answer.
  using Job = std::function<HttpResponse()>;
  // What a handler does with a request: answers it at once (on the event
  // thread), or hands a job to the worker.
  using Reply = std::variant<HttpResponse, Job>;
  using Handler = std::function<Reply(const HttpRequest&)>;
  // The answer for a request the server itself refuses (malformed, too
  // large, too slow, busy) or whose handler threw: status and a one-line
  // reason. Called from both threads.
  using ErrorResponder = std::function<HttpResponse(int status, std::string_view reason)>;

  HttpServer(HttpServerOptions options, Handler handler, ErrorResponder errors);
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;
  ~HttpServer();  // stop()

  // Binds and listens (port() is known from then on); nothing is answered
  // before start(). Throws ListenError. Idempotent.
  void listen();
  // listen() if not done yet, then starts the threads.
  void start();
  // The bound port (after start()).
  int port() const noexcept;
  // Closes the listening socket and every connection at once, whatever the
  // clients do, and joins the threads: returns within a few milliseconds,
  // unless a job is running on the worker, which it lets finish (queued
  // ones are dropped). Idempotent.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gearshift::serve
