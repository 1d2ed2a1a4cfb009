// The dashboard's HTTP server (docs/dashboard.md): serves the embedded page
// and the JSON API over a session::LiveControl (serve/http_server.hpp: one
// event thread that no client can hold, and a worker for gearbox and
// stability changes, which may wait for the loop). Only requests whose Host
// (and Origin, when sent) name this server are answered (serve/host_policy.hpp).
// Reads only call LiveControl's read methods, which never wait for the
// control thread; every write needs the token and is validated completely
// (serve/api.hpp) before anything reaches the session.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "gearshift/core/embedded_file.hpp"
#include "gearshift/session/live_session.hpp"

namespace gearshift::serve {

struct DashboardServerOptions {
  std::string bind_address{"127.0.0.1"};
  int port{0};             // 0: any free port (port() says which)
  std::string token;       // empty: a fresh make_token()
  bool test_hooks{false};  // POST /api/test/fault exists
  // More Host names to answer (serve --allow-host NAME[:PORT]).
  std::vector<std::string> allowed_hosts;
  // Open connections at most; at the cap, the one that has gone longest
  // without completing a request is closed for a new one.
  std::size_t max_connections{256};
  // The page and its assets; null: the embedded web/dashboard/ (web_assets()).
  // Must outlive the server.
  const std::vector<EmbeddedFile>* assets{nullptr};
};

class DashboardServer {
 public:
  using Options = DashboardServerOptions;

  // `control` must outlive the server. Binds nothing yet.
  DashboardServer(session::LiveControl& control, Options options);
  DashboardServer(const DashboardServer&) = delete;
  DashboardServer& operator=(const DashboardServer&) = delete;
  ~DashboardServer();  // stop()

  // Binds and starts answering on its own threads; returns once it listens.
  // Throws InputError("--port", ...) when the port is taken or not allowed,
  // InputError("--bind", ...) when the address cannot be bound,
  // InputError("--allow-host", ...) for a name that is not a host name.
  void start();
  // The bound port (after start()).
  int port() const noexcept;
  const std::string& token() const noexcept;
  // Closes the port and every connection at once, whatever the clients do,
  // and joins: within milliseconds, unless a gearbox or stability change is
  // being made, which it lets finish (the session bounds it: 500 ms at
  // most). Idempotent.
  void stop();

  // 128 random bits from std::random_device, as 32 lowercase hex digits.
  static std::string make_token();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gearshift::serve
