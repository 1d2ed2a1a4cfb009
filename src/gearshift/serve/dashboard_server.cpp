#include "gearshift/serve/dashboard_server.hpp"

#include <cerrno>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <string_view>
#include <utility>
#include <variant>

#include <fmt/format.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/serve/api.hpp"
#include "gearshift/serve/host_policy.hpp"
#include "gearshift/serve/http_server.hpp"
#include "gearshift/serve/web_assets.hpp"

namespace gearshift::serve {
namespace {

using nlohmann::json;
using Reply = HttpServer::Reply;

HttpResponse json_response(int status, const json& document) {
  HttpResponse response;
  response.status = status;
  response.content_type = "application/json";
  response.body = to_body(document);
  response.headers = {{"Cache-Control", "no-store"}, {"X-Content-Type-Options", "nosniff"}};
  return response;
}

HttpResponse error_response(int status, std::string_view error) {
  return json_response(status, error_json(error));
}

HttpResponse not_allowed(const HttpRequest& req, const char* allowed) {
  HttpResponse response =
      error_response(405, fmt::format("{} is not allowed on {} (allowed: {})",
                                      printable(req.method, 16), printable(req.path), allowed));
  response.headers.push_back({"Allow", allowed});
  return response;
}

bool is_read_method(const std::string& method) noexcept {
  return method == "GET" || method == "HEAD";
}

// The two writes that may wait for the control loop to take an earlier swap
// (up to the session's 500 ms) and read a file: made on the server's worker,
// never on the thread that answers everything else.
bool may_wait(const WriteCommand& command) noexcept {
  return std::holds_alternative<command::SetGearbox>(command) ||
         std::holds_alternative<command::SetStability>(command);
}

}  // namespace

struct DashboardServer::Impl {
  Impl(session::LiveControl& live, Options opts)
      : control(live),
        options(std::move(opts)),
        http(
            server_options(options), [this](const HttpRequest& req) { return handle(req); },
            [](int status, std::string_view reason) { return error_response(status, reason); }) {
    if (options.token.empty()) {
      options.token = make_token();
    }
    const std::vector<EmbeddedFile>& files =
        options.assets != nullptr ? *options.assets : web_assets();
    for (const EmbeddedFile& file : files) {
      assets.emplace(std::string("/") + std::string(file.path), file);
    }
  }

  static HttpServerOptions server_options(const Options& options) {
    HttpServerOptions http;
    http.bind_address = options.bind_address;
    http.port = options.port;
    http.limits.max_body_bytes = kMaxBodyBytes;
    http.max_connections = options.max_connections;
    return http;
  }

  Reply handle(const HttpRequest& req) const;
  std::optional<HttpResponse> refuse_host_or_origin(const HttpRequest& req) const;
  HttpResponse serve_asset(const HttpRequest& req) const;
  HttpResponse serve_read(ReadPath path, const HttpRequest& req) const;
  Reply serve_write(WritePath path, const HttpRequest& req) const;
  WriteContext write_context(WritePath path) const;
  HttpResponse answer(const session::CommandResult& result) const;

  session::LiveControl& control;
  Options options;
  std::map<std::string, EmbeddedFile, std::less<>> assets;  // "/index.html" -> file
  // Set in start(), after the bind (it needs the port) and before the
  // server's threads run; read-only from then on.
  std::optional<HostPolicy> hosts;
  HttpServer http;
  std::mutex lifecycle_mutex;  // start() / stop()
  bool started{false};
};

std::optional<HttpResponse> DashboardServer::Impl::refuse_host_or_origin(
    const HttpRequest& req) const {
  const std::optional<std::string_view> host = req.header("Host");
  if (!host) {
    return error_response(421, fmt::format("a Host header naming this server is required "
                                           "(expected {})",
                                           hosts->describe()));
  }
  if (!hosts->accepts_host(*host)) {
    return error_response(421, fmt::format("Host '{}' is not this server (expected {}; serve "
                                           "--allow-host adds names)",
                                           printable(*host), hosts->describe()));
  }
  if (req.header_count("Origin") > 1) {
    return error_response(403, "more than one Origin header");
  }
  if (const std::optional<std::string_view> origin = req.header("Origin")) {
    if (!hosts->accepts_origin(*origin)) {
      return error_response(403, fmt::format("Origin '{}' may not use this server (expected "
                                             "http:// and {})",
                                             printable(*origin), hosts->describe()));
    }
  }
  return std::nullopt;
}

Reply DashboardServer::Impl::handle(const HttpRequest& req) const {
  if (std::optional<HttpResponse> refused = refuse_host_or_origin(req)) {
    return *std::move(refused);
  }
  const std::string& path = req.path;
  if (path.rfind("/api/", 0) != 0) {
    return serve_asset(req);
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
    return error_response(404, fmt::format("no such path: {}", printable(path)));
  }
  if (is_read_method(req.method) && read) {
    return serve_read(*read, req);
  }
  if (req.method == "POST" && write) {
    return serve_write(write_which, req);
  }
  return not_allowed(req, read && write ? "GET, POST" : (read ? "GET" : "POST"));
}

HttpResponse DashboardServer::Impl::serve_asset(const HttpRequest& req) const {
  const std::string path = req.path == "/" ? std::string("/index.html") : req.path;
  const auto it = assets.find(path);
  if (it == assets.end()) {
    return error_response(404, fmt::format("no such path: {}", printable(req.path)));
  }
  if (!is_read_method(req.method)) {
    return not_allowed(req, "GET");
  }
  const EmbeddedFile& file = it->second;
  HttpResponse response;
  response.status = 200;
  response.content_type = std::string(content_type_for(file.path));
  response.body = std::string(file.content);
  response.headers = {// Always revalidated: a rebuilt binary serves its own page at once.
                      {"Cache-Control", "no-cache"},
                      {"X-Content-Type-Options", "nosniff"},
                      // The page's address carries the token (?token=): never pass it on.
                      {"Referrer-Policy", "no-referrer"}};
  return response;
}

HttpResponse DashboardServer::Impl::serve_read(ReadPath path, const HttpRequest& req) const {
  switch (path) {
    case ReadPath::Info:
      return json_response(200, info_json(control.info()));
    case ReadPath::Gearbox: {
      const std::shared_ptr<const gearbox::GearboxProfile> profile = control.gearbox();
      if (!profile) {
        return error_response(409, "no gearbox profile is being rendered");
      }
      return json_response(200, gearbox_json(*profile, control.latest().gearbox_generation));
    }
    case ReadPath::State: {
      const session::LiveFrame frame = control.latest();
      const std::shared_ptr<const gearbox::GearboxProfile> profile = control.gearbox();
      return json_response(
          200, state_json(frame, profile.get(), control.stability(), control.recording()));
    }
    case ReadPath::Trace: {
      std::variant<QueryParameters, std::string> decoded = decode_query(req.query);
      if (decoded.index() == 1) {
        return error_response(400, std::get<1>(decoded));
      }
      std::optional<std::string> since;
      std::optional<std::string> max;
      for (auto& [name, value] : std::get<0>(decoded)) {
        std::optional<std::string>* slot =
            name == "since" ? &since : (name == "max" ? &max : nullptr);
        if (slot == nullptr) {
          continue;
        }
        if (slot->has_value()) {
          return error_response(400, fmt::format("{}: given more than once", name));
        }
        *slot = std::move(value);
      }
      std::variant<TraceQuery, std::string> query = parse_trace_query(since, max);
      if (query.index() == 1) {
        return error_response(400, std::get<1>(query));
      }
      const TraceQuery& q = std::get<0>(query);
      // Everything after `since` that the history holds (10 s: well under
      // kMaxTracePoints), so the answer can say how many it leaves out.
      return json_response(200, trace_json(control.trace_since(q.since_tick, kMaxTracePoints),
                                           q.since_tick, q.max_points));
    }
  }
  return error_response(404, "no such path");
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

HttpResponse DashboardServer::Impl::answer(const session::CommandResult& result) const {
  if (result.ok) {
    return json_response(200, ok_json());
  }
  return error_response(
      result.conflict ? 409 : 400,
      printable(result.error.empty() ? std::string("refused") : result.error, 240));
}

Reply DashboardServer::Impl::serve_write(WritePath path, const HttpRequest& req) const {
  const std::string_view header = kTokenHeader;
  if (req.header_count(header) > 1) {
    return error_response(403, fmt::format("more than one {} header", header));
  }
  const std::string_view presented = req.header(header).value_or(std::string_view());
  if (!tokens_equal(options.token, presented)) {
    return error_response(403, presented.empty()
                                   ? fmt::format("missing token: send it in the {} header", header)
                                   : fmt::format("wrong token in the {} header", header));
  }
  ParsedWrite parsed = parse_write(path, req.body, write_context(path));
  if (!parsed.command) {
    return error_response(400, parsed.error);
  }
  if (may_wait(*parsed.command)) {
    return HttpServer::Job([this, command = std::move(*parsed.command)] {
      return answer(serve::apply(control, command));
    });
  }
  return answer(serve::apply(control, *parsed.command));
}

DashboardServer::DashboardServer(session::LiveControl& control, Options options)
    : impl_(std::make_unique<Impl>(control, std::move(options))) {}

DashboardServer::~DashboardServer() { stop(); }

void DashboardServer::start() {
  const std::lock_guard<std::mutex> lock(impl_->lifecycle_mutex);
  if (impl_->started) {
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
  for (const std::string& name : impl_->options.allowed_hosts) {
    check_allowed_host(name);
  }
  try {
    impl_->http.listen();
  } catch (const ListenError& e) {
    const int error = e.error_number();
    if (error == EADDRINUSE || error == EACCES) {
      throw InputError("--port", fmt::format("cannot listen on {} port {}: {} (choose another "
                                             "port, or 0 for any free one)",
                                             printable(address), requested_port, e.what()));
    }
    throw InputError("--bind", fmt::format("cannot listen on '{}': {} (expected an address of "
                                           "this machine, e.g. 127.0.0.1)",
                                           printable(address), e.what()));
  }
  impl_->hosts.emplace(address, impl_->http.port(), impl_->options.allowed_hosts);
  impl_->http.start();
  impl_->started = true;
}

int DashboardServer::port() const noexcept { return impl_->http.port(); }

const std::string& DashboardServer::token() const noexcept { return impl_->options.token; }

void DashboardServer::stop() {
  const std::lock_guard<std::mutex> lock(impl_->lifecycle_mutex);
  impl_->http.stop();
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
