// Which Host and Origin headers the dashboard answers (docs/dashboard.md,
// "Host and Origin"). A page from another site can make a browser send
// requests here (DNS rebinding: the attacker's name resolves to this
// machine); such a request carries the attacker's name in Host, so only the
// names the server was bound to, or was told to accept, are answered:
//   - the bound address with its port ("127.0.0.1:8765", "[::1]:8765");
//   - "localhost:PORT" when bound to a loopback address or to a wildcard
//     (bound to "localhost": also 127.0.0.1 and [::1] with the port);
//   - bound to a wildcard (0.0.0.0 or ::): any IP literal with the port
//     (a browser that sends one has connected to that address, which no DNS
//     name can redirect), never an arbitrary DNS name;
//   - the names given with `serve --allow-host NAME[:PORT]` (the port
//     defaults to the bound one: a tunnel's local port may differ).
// An Origin header, when sent, must be "http://" and an accepted host.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gearshift::serve {

class HostPolicy {
 public:
  // `bind_address` as given to --bind (an address or a name), `port` the
  // bound one, `allowed_hosts` the --allow-host values (checked with
  // check_allowed_host() first).
  HostPolicy(const std::string& bind_address, int port,
             const std::vector<std::string>& allowed_hosts);

  // A Host header value ("127.0.0.1:8765"; without a port: 80).
  bool accepts_host(std::string_view host) const;
  // An Origin header value ("http://127.0.0.1:8765"); "null" is refused.
  bool accepts_origin(std::string_view origin) const;
  // What is accepted, for the refusal's message: "127.0.0.1:8765 or
  // localhost:8765".
  std::string describe() const;

 private:
  bool any_ip_literal_{false};
  int port_{0};
  std::vector<std::pair<std::string, int>> hosts_;  // normalized host, port
};

// An --allow-host value: a DNS name or an IP literal (IPv6 in brackets),
// optionally ":PORT" (1..65535). Throws InputError("--allow-host", ...).
void check_allowed_host(const std::string& name);

}  // namespace gearshift::serve
