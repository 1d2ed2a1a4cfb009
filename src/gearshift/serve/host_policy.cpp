#include "gearshift/serve/host_policy.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/serve/printable.hpp"

namespace gearshift::serve {
namespace {

constexpr int kHttpDefaultPort = 80;
constexpr int kMaxPort = 65535;
constexpr std::size_t kMaxNameBytes = 253;  // a DNS name (RFC 1035 2.3.4)

struct HostPort {
  std::string host;  // lower case; an IP literal in its canonical form
  std::optional<int> port;
  bool ip_literal{false};
};

std::string lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(), [](char c) {
    return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
  });
  return out;
}

std::optional<int> parse_port(std::string_view text) {
  if (text.empty() || text.size() > 5) {
    return std::nullopt;
  }
  int port = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') {
      return std::nullopt;
    }
    port = port * 10 + (c - '0');
  }
  if (port < 1 || port > kMaxPort) {
    return std::nullopt;
  }
  return port;
}

// The canonical text of an address of `family` (AF_INET: "127.0.0.1",
// AF_INET6: "::1"), nullopt if `text` is not one.
std::optional<std::string> canonical_address(int family, const std::string& text) {
  in6_addr address{};  // room for either family
  if (::inet_pton(family, text.c_str(), &address) != 1) {
    return std::nullopt;
  }
  std::array<char, INET6_ADDRSTRLEN> out{};
  if (::inet_ntop(family, &address, out.data(), out.size()) == nullptr) {
    return std::nullopt;
  }
  return std::string(out.data());
}

std::optional<std::string> canonical_ipv4(const std::string& text) {
  return canonical_address(AF_INET, text);
}

// "[canonical IPv6]" from an IPv6 address without brackets.
std::optional<std::string> canonical_ipv6(const std::string& text) {
  const std::optional<std::string> address = canonical_address(AF_INET6, text);
  return address ? std::optional<std::string>("[" + *address + "]") : std::nullopt;
}

bool is_dns_name(std::string_view name) {
  if (name.empty() || name.size() > kMaxNameBytes || name.front() == '.' || name.front() == '-') {
    return false;
  }
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
           c == '.';
  });
}

// "host", "host:port", "[v6]" or "[v6]:port"; nullopt when it is none.
std::optional<HostPort> parse_host_port(std::string_view text) {
  HostPort out;
  std::string_view host = text;
  std::string_view port;
  bool has_port = false;
  if (!text.empty() && text.front() == '[') {
    const std::size_t close = text.find(']');
    if (close == std::string_view::npos) {
      return std::nullopt;
    }
    host = text.substr(1, close - 1);
    const std::string_view rest = text.substr(close + 1);
    if (!rest.empty()) {
      if (rest.front() != ':') {
        return std::nullopt;
      }
      port = rest.substr(1);
      has_port = true;
    }
    const std::optional<std::string> v6 = canonical_ipv6(std::string(host));
    if (!v6) {
      return std::nullopt;
    }
    out.host = *v6;
    out.ip_literal = true;
  } else {
    const std::size_t colon = text.find(':');
    if (colon != std::string_view::npos) {
      host = text.substr(0, colon);
      port = text.substr(colon + 1);
      has_port = true;
    }
    if (!is_dns_name(host)) {
      return std::nullopt;
    }
    if (const std::optional<std::string> v4 = canonical_ipv4(std::string(host))) {
      out.host = *v4;
      out.ip_literal = true;
    } else {
      out.host = lower(host);
    }
  }
  if (has_port) {
    out.port = parse_port(port);
    if (!out.port) {
      return std::nullopt;
    }
  }
  return out;
}

// The bound address as a host: an IP literal in canonical form (IPv6 in
// brackets), or the name in lower case.
std::string bound_host(const std::string& bind_address) {
  if (const std::optional<std::string> v4 = canonical_ipv4(bind_address)) {
    return *v4;
  }
  if (const std::optional<std::string> v6 = canonical_ipv6(bind_address)) {
    return *v6;
  }
  if (!bind_address.empty() && bind_address.front() == '[') {
    if (const std::optional<HostPort> parsed = parse_host_port(bind_address)) {
      return parsed->host;
    }
  }
  return lower(bind_address);
}

bool is_loopback(const std::string& host) {
  return host == "localhost" || host == "[::1]" || host.rfind("127.", 0) == 0;
}

bool is_wildcard(const std::string& host) { return host == "0.0.0.0" || host == "[::]"; }

std::string shown(const std::string& host, int port) { return fmt::format("{}:{}", host, port); }

}  // namespace

HostPolicy::HostPolicy(const std::string& bind_address, int port,
                       const std::vector<std::string>& allowed_hosts)
    : port_(port) {
  const std::string bound = bound_host(bind_address);
  if (is_wildcard(bound)) {
    any_ip_literal_ = true;
  } else {
    hosts_.emplace_back(bound, port);
  }
  if ((is_wildcard(bound) || is_loopback(bound)) && bound != "localhost") {
    hosts_.emplace_back("localhost", port);
  }
  if (bound == "localhost") {  // bound to whichever loopback address it resolved to
    hosts_.emplace_back("127.0.0.1", port);
    hosts_.emplace_back("[::1]", port);
  }
  for (const std::string& name : allowed_hosts) {
    if (const std::optional<HostPort> parsed = parse_host_port(name)) {
      hosts_.emplace_back(parsed->host, parsed->port.value_or(port));
    }
  }
}

bool HostPolicy::accepts_host(std::string_view host) const {
  const std::optional<HostPort> parsed = parse_host_port(host);
  if (!parsed) {
    return false;
  }
  const int port = parsed->port.value_or(kHttpDefaultPort);
  if (any_ip_literal_ && parsed->ip_literal && port == port_) {
    return true;
  }
  return std::any_of(hosts_.begin(), hosts_.end(), [&](const std::pair<std::string, int>& h) {
    return h.first == parsed->host && h.second == port;
  });
}

bool HostPolicy::accepts_origin(std::string_view origin) const {
  constexpr std::string_view kScheme = "http://";
  if (origin.size() <= kScheme.size() || lower(origin.substr(0, kScheme.size())) != kScheme) {
    return false;
  }
  return accepts_host(origin.substr(kScheme.size()));
}

std::string HostPolicy::describe() const {
  std::vector<std::string> names;
  if (any_ip_literal_) {
    names.push_back(fmt::format("an IP address with port {}", port_));
  }
  for (const auto& [host, port] : hosts_) {
    names.push_back(shown(host, port));
  }
  return fmt::format("{}", fmt::join(names, " or "));
}

void check_allowed_host(const std::string& name) {
  const std::optional<HostPort> parsed = parse_host_port(name);
  if (!parsed) {
    throw InputError("--allow-host",
                     fmt::format("expected a host name or an IP address, optionally with "
                                 ":PORT (1..65535), e.g. gearshift.local or 192.168.1.5:8765; "
                                 "got '{}'",
                                 printable(name)));
  }
}

}  // namespace gearshift::serve
