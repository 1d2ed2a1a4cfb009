#include "serve/dashboard_server.hpp"

#include <atomic>
#include <cerrno>
#include <chrono>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <string_view>
#include <system_error>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <sys/socket.h>

#include "core/input_error.hpp"
#include "serve/api.hpp"
#include "serve/httplib_abi.hpp"
#include "serve/web_assets.hpp"

namespace gearshift::serve {
namespace {

using nlohmann::json;

// A slow or stalled client holds one of httplib's workers at most this long
// per read or write, and an idle kept-alive connection this long (which also
// bounds how long stop() waits for it). Assumption: generous for loopback.
constexpr int kSocketTimeoutS = 2;
constexpr int kKeepAliveTimeoutS = 1;
constexpr std::size_t kKeepAliveMaxRequests = 100;
constexpr auto kListenWaitLimit = std::chrono::seconds(10);

void send_json(httplib::Response& res, int status, const json& document) {
  res.status = status;
  res.set_content(to_body(document), "application/json");
  res.set_header("Cache-Control", "no-store");
  res.set_header("X-Content-Type-Options", "nosniff");
}

void send_error(httplib::Response& res, int status, std::string_view error) {
  send_json(res, status, error_json(error));
}

std::string_view reason_for(int status) noexcept {
  switch (status) {
    case 400:
      return "bad request";
    case 403:
      return "missing or wrong token";
    case 404:
      return "no such path";
    case 405:
      return "method not allowed on this path";
    case 411:
      return "a body needs a Content-Length (chunked bodies are not accepted)";
    case 413:
      return "body larger than 64 KiB";
    case 414:
      return "request line too long";
    case 500:
      return "internal error";
    default:
      return "request failed";
  }
}

bool expects_body(const std::string& method) noexcept {
  return method == "POST" || method == "PUT" || method == "PATCH" || method == "DELETE";
}

// SO_REUSEADDR (a restart may bind while old connections linger in
// TIME_WAIT) but not httplib's default SO_REUSEPORT, with which a second
// server of the same user could bind the same port and share its requests.
void listening_socket_options(socket_t sock) {
  const int yes = 1;
  (void)::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
}

}  // namespace

struct DashboardServer::Impl {
  Impl(session::LiveControl& live, Options opts) : control(live), options(std::move(opts)) {
    if (options.token.empty()) {
      options.token = make_token();
    }
    const std::vector<EmbeddedFile>& files =
        options.assets != nullptr ? *options.assets : web_assets();
    for (const EmbeddedFile& file : files) {
      assets.emplace(std::string("/") + std::string(file.path), file);
    }
    configure();
  }

  void configure();
  void handle(const httplib::Request& req, httplib::Response& res) const;
  void serve_asset(const httplib::Request& req, httplib::Response& res) const;
  void serve_read(ReadPath path, const httplib::Request& req, httplib::Response& res) const;
  void serve_write(WritePath path, const httplib::Request& req, httplib::Response& res) const;
  WriteContext write_context(WritePath path) const;

  session::LiveControl& control;
  Options options;
  std::map<std::string, EmbeddedFile, std::less<>> assets;  // "/index.html" -> file
  httplib::Server server;
  std::mutex lifecycle_mutex;  // start() / stop()
  std::thread listener;
  std::atomic<bool> listen_returned{false};
  int bound_port{0};
};

void DashboardServer::Impl::configure() {
  server.set_payload_max_length(kMaxBodyBytes);
  server.set_read_timeout(kSocketTimeoutS, 0);
  server.set_write_timeout(kSocketTimeoutS, 0);
  server.set_keep_alive_timeout(kKeepAliveTimeoutS);
  server.set_keep_alive_max_count(kKeepAliveMaxRequests);
  server.set_socket_options(listening_socket_options);
  // An answer goes out in two writes (headers, body): without this, Nagle's
  // algorithm holds the body until the client's delayed ACK (~40 ms each).
  server.set_tcp_nodelay(true);

  const httplib::Server::Handler route = [this](const httplib::Request& req,
                                                httplib::Response& res) { handle(req, res); };
  server.Get(".*", route);
  server.Post(".*", route);
  server.Put(".*", route);
  server.Patch(".*", route);
  server.Delete(".*", route);

  // Runs before httplib reads a body. httplib would read a chunked body or
  // one without a length without any limit: refuse the first, and treat the
  // second as the empty body HTTP/1.1 says it is (RFC 9112 6.3).
  server.set_pre_routing_handler(
      [this](const httplib::Request& req,
             httplib::Response& res) -> httplib::Server::HandlerResponse {
        if (!expects_body(req.method)) {
          return httplib::Server::HandlerResponse::Unhandled;
        }
        if (req.has_header("Transfer-Encoding")) {
          send_error(res, 411, reason_for(411));
          return httplib::Server::HandlerResponse::Handled;
        }
        if (!req.has_header("Content-Length")) {
          handle(req, res);
          return httplib::Server::HandlerResponse::Handled;
        }
        return httplib::Server::HandlerResponse::Unhandled;
      });

  // httplib's own refusals (413, a request it cannot parse) come with an
  // empty body: give them the JSON error body of every other answer.
  server.set_error_handler(httplib::Server::HandlerWithResponse(
      [](const httplib::Request& /*req*/,
         httplib::Response& res) -> httplib::Server::HandlerResponse {
        if (!res.body.empty()) {
          return httplib::Server::HandlerResponse::Unhandled;
        }
        send_error(res, res.status, reason_for(res.status));
        return httplib::Server::HandlerResponse::Handled;
      }));

  server.set_exception_handler(
      [](const httplib::Request& /*req*/, httplib::Response& res, const std::exception_ptr& error) {
        std::string what = "unknown exception";
        try {
          if (error) {
            std::rethrow_exception(error);
          }
        } catch (const std::exception& e) {
          what = e.what();
        } catch (...) {
          what = "unknown exception";
        }
        res.headers.clear();
        send_error(res, 500, "internal error: " + printable(what, 200));
      });
}

void DashboardServer::Impl::handle(const httplib::Request& req, httplib::Response& res) const {
  const std::string& path = req.path;
  const bool is_get = req.method == "GET" || req.method == "HEAD";
  const bool is_post = req.method == "POST";
  if (path.rfind("/api/", 0) != 0) {
    serve_asset(req, res);
    return;
  }
  const std::optional<ReadPath> read = read_path(path);
  // The test hook's path does not exist unless the hooks are on. A plain
  // value and a flag rather than an optional: GCC 12 at -O2 reports a false
  // -Wmaybe-uninitialized on the optional's payload here (GCC PR 80635).
  WritePath write_which = WritePath::Enable;
  bool write = false;
  if (const std::optional<WritePath> found = write_path(path)) {
    write_which = *found;
    write = write_which != WritePath::TestFault || options.test_hooks;
  }
  if (!read && !write) {
    send_error(res, 404, fmt::format("no such path: {}", printable(path)));
    return;
  }
  if (is_get && read) {
    serve_read(*read, req, res);
    return;
  }
  if (is_post && write) {
    serve_write(write_which, req, res);
    return;
  }
  const char* allowed = read && write ? "GET, POST" : (read ? "GET" : "POST");
  send_error(res, 405,
             fmt::format("{} is not allowed on {} (allowed: {})", printable(req.method, 16),
                         printable(path), allowed));
  res.set_header("Allow", allowed);
}

void DashboardServer::Impl::serve_asset(const httplib::Request& req, httplib::Response& res) const {
  const std::string path = req.path == "/" ? std::string("/index.html") : req.path;
  const auto it = assets.find(path);
  if (it == assets.end()) {
    send_error(res, 404, fmt::format("no such path: {}", printable(req.path)));
    return;
  }
  if (req.method != "GET" && req.method != "HEAD") {
    send_error(res, 405,
               fmt::format("{} is not allowed on {} (allowed: GET)", printable(req.method, 16),
                           printable(req.path)));
    res.set_header("Allow", "GET");
    return;
  }
  const EmbeddedFile& file = it->second;
  res.status = 200;
  res.set_content(std::string(file.content), std::string(content_type_for(file.path)));
  // Always revalidated: a rebuilt binary serves its own page at once.
  res.set_header("Cache-Control", "no-cache");
  res.set_header("X-Content-Type-Options", "nosniff");
  // The page's address carries the token (?token=): never pass it on.
  res.set_header("Referrer-Policy", "no-referrer");
}

void DashboardServer::Impl::serve_read(ReadPath path, const httplib::Request& req,
                                       httplib::Response& res) const {
  switch (path) {
    case ReadPath::Info:
      send_json(res, 200, info_json(control.info()));
      return;
    case ReadPath::Gearbox: {
      const std::shared_ptr<const gearbox::GearboxProfile> profile = control.gearbox();
      if (!profile) {
        send_error(res, 409, "no gearbox profile is being rendered");
        return;
      }
      send_json(res, 200, gearbox_json(*profile, control.latest().gearbox_generation));
      return;
    }
    case ReadPath::State: {
      const session::LiveFrame frame = control.latest();
      const std::shared_ptr<const gearbox::GearboxProfile> profile = control.gearbox();
      send_json(res, 200, state_json(frame, profile.get(), control.stability()));
      return;
    }
    case ReadPath::Trace: {
      const auto param = [&req](const char* name) -> std::optional<std::string> {
        if (!req.has_param(name)) {
          return std::nullopt;
        }
        return req.get_param_value(name);
      };
      std::variant<TraceQuery, std::string> query = parse_trace_query(param("since"), param("max"));
      if (query.index() == 1) {
        send_error(res, 400, std::get<1>(query));
        return;
      }
      const TraceQuery& q = std::get<0>(query);
      send_json(res, 200,
                trace_json(control.trace_since(q.since_tick, q.max_points), q.since_tick));
      return;
    }
  }
  send_error(res, 404, "no such path");
}

WriteContext DashboardServer::Impl::write_context(WritePath path) const {
  WriteContext context;
  if (path == WritePath::Gearbox || path == WritePath::Operator) {
    session::LiveInfo info = control.info();
    context.selection_range_m = info.selection_range_m;
    context.engagement_range_m = info.engagement_range_m;
    context.gearboxes = std::move(info.gearboxes);
  }
  if (path == WritePath::Operator) {
    if (const auto profile = control.gearbox()) {
      for (const gearbox::GearProfile& gear : profile->gears) {
        context.gears.push_back(gear.name);
      }
    }
  }
  return context;
}

void DashboardServer::Impl::serve_write(WritePath path, const httplib::Request& req,
                                        httplib::Response& res) const {
  const std::string header(kTokenHeader);
  const std::string presented =
      req.has_header(header) ? req.get_header_value(header) : std::string();
  if (!tokens_equal(options.token, presented)) {
    send_error(res, 403,
               presented.empty() ? fmt::format("missing token: send it in the {} header", header)
                                 : fmt::format("wrong token in the {} header", header));
    return;
  }
  const ParsedWrite parsed = parse_write(path, req.body, write_context(path));
  if (!parsed.command) {
    send_error(res, 400, parsed.error);
    return;
  }
  const session::CommandResult result = apply(control, *parsed.command);
  if (result.ok) {
    send_json(res, 200, ok_json());
    return;
  }
  send_error(res, result.conflict ? 409 : 400,
             printable(result.error.empty() ? std::string("refused") : result.error, 240));
}

DashboardServer::DashboardServer(session::LiveControl& control, Options options)
    : impl_(std::make_unique<Impl>(control, std::move(options))) {}

DashboardServer::~DashboardServer() { stop(); }

void DashboardServer::start() {
  const std::lock_guard<std::mutex> lock(impl_->lifecycle_mutex);
  if (impl_->listener.joinable()) {
    return;
  }
  const std::string& address = impl_->options.bind_address;
  const int requested_port = impl_->options.port;
  if (requested_port < 0 || requested_port > 65535) {
    throw InputError("--port",
                     fmt::format("expected 0 (any free port) or 1..65535, got {}", requested_port));
  }
  if (address.empty()) {
    throw InputError("--bind", "expected an address of this machine, e.g. 127.0.0.1");
  }
  errno = 0;
  const int bound =
      requested_port == 0
          ? impl_->server.bind_to_any_port(address)
          : (impl_->server.bind_to_port(address, requested_port) ? requested_port : -1);
  if (bound <= 0) {
    const int error = errno;
    const std::string why = error != 0 ? std::error_code(error, std::generic_category()).message()
                                       : std::string("address not found");
    if (error == EADDRINUSE || error == EACCES) {
      throw InputError("--port", fmt::format("cannot listen on {} port {}: {} (choose another "
                                             "port, or 0 for any free one)",
                                             printable(address), requested_port, why));
    }
    throw InputError("--bind", fmt::format("cannot listen on '{}': {} (expected an address of "
                                           "this machine, e.g. 127.0.0.1)",
                                           printable(address), why));
  }
  impl_->bound_port = bound;
  impl_->listen_returned = false;
  impl_->listener = std::thread([impl = impl_.get()] {
    impl->server.listen_after_bind();
    impl->listen_returned = true;
  });
  // httplib's stop() does nothing until the loop runs: wait for it, so that
  // a stop() right after start() cannot be lost.
  const auto give_up = std::chrono::steady_clock::now() + kListenWaitLimit;
  while (!impl_->server.is_running() && !impl_->listen_returned &&
         std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

int DashboardServer::port() const noexcept { return impl_->bound_port; }

const std::string& DashboardServer::token() const noexcept { return impl_->options.token; }

void DashboardServer::stop() {
  const std::lock_guard<std::mutex> lock(impl_->lifecycle_mutex);
  if (!impl_->listener.joinable()) {
    return;
  }
  // start() waited for the loop to run, so this one stop() cannot be lost
  // (httplib's stop() does nothing before the loop runs, and may be called
  // only once while it runs).
  while (!impl_->server.is_running() && !impl_->listen_returned) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  impl_->server.stop();
  impl_->listener.join();
}

std::string DashboardServer::make_token() {
  std::random_device device;
  static_assert(std::random_device::max() >= 0xFFFFFFFFU, "32 random bits per draw");
  std::string token;
  constexpr int kDraws = 4;  // 4 x 32 = 128 bits
  for (int i = 0; i < kDraws; ++i) {
    token += fmt::format("{:08x}", static_cast<std::uint32_t>(device()));
  }
  return token;
}

}  // namespace gearshift::serve
