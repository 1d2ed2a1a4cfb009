// A strict, incremental HTTP/1.1 request parser (RFC 9112), without sockets:
// bytes go in as they arrive, in pieces of any size, and a request comes out
// once its request line, its headers and its Content-Length body are all
// there, or a refusal (status and a one-line reason) as soon as the bytes
// show one. What it accepts is less than RFC 9112 allows, on purpose:
// CRLF line ends only, origin-form targets only ("/path?query"), no header
// folding, no control characters anywhere in the head (a NUL in a header
// value is refused, not cut off), one Host, Content-Length values that all
// agree, and no Transfer-Encoding at all (a chunked body is 411).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace gearshift::serve {

struct HttpLimits {
  std::size_t max_request_line_bytes{std::size_t{8} * 1024};  // longer: 414
  std::size_t max_header_bytes{std::size_t{16} * 1024};  // the header lines together; more: 431
  std::size_t max_header_count{64};                      // more: 431
  std::size_t max_body_bytes{std::size_t{64} * 1024};    // a larger Content-Length: 413
};

struct HttpHeader {
  std::string name;   // as sent
  std::string value;  // without the leading and trailing blanks
};

struct HttpRequest {
  std::string method;    // "GET", "POST", ... (case-sensitive, as HTTP says)
  std::string target;    // the request target as sent: "/api/trace?since=5"
  std::string path;      // the target before '?', not decoded
  std::string query;     // the target after '?', not decoded; empty without one
  int minor_version{1};  // HTTP/1.0 or HTTP/1.1
  std::vector<HttpHeader> headers;
  std::string body;

  // The first value of the header `name` (compared case-insensitively).
  std::optional<std::string_view> header(std::string_view name) const;
  std::size_t header_count(std::string_view name) const;
  // HTTP/1.1 unless "Connection: close"; HTTP/1.0 only with "keep-alive".
  bool keep_alive() const;
};

// A request refused before it is complete: the status and why (one line).
struct HttpError {
  int status{400};
  std::string reason;
};

class HttpRequestParser {
 public:
  enum class Status : std::uint8_t {
    NeedMore,  // the request is not complete yet
    Complete,  // request() holds it; take() it to parse the next one
    Failed,    // error() says why; nothing more is parsed (close the connection)
  };

  explicit HttpRequestParser(HttpLimits limits = {});

  // Appends `bytes` and parses as far as they go.
  Status feed(std::string_view bytes);
  Status status() const noexcept { return status_; }
  // Some bytes of a request that is not complete yet are buffered.
  bool in_request() const noexcept;
  // The head is complete, the body not yet, and the client asked to be told
  // to send it ("Expect: 100-continue").
  bool awaits_continue() const noexcept;
  // Bytes buffered (of this request and any after it).
  std::size_t buffered_bytes() const noexcept { return buffer_.size(); }

  // After Complete.
  const HttpRequest& request() const noexcept { return request_; }
  // Hands the complete request over and goes on with the bytes after it (a
  // pipelined request: status() may be Complete again at once).
  HttpRequest take();
  // After Failed.
  const HttpError& error() const noexcept { return error_; }

 private:
  enum class Phase : std::uint8_t { RequestLine, Headers, Body, Done };

  void parse();
  bool parse_request_line(std::string_view line);
  bool parse_header_line(std::string_view line);
  bool finish_head();
  void fail(int status, std::string reason);

  HttpLimits limits_;
  std::string buffer_;
  std::size_t position_{0};  // where the next line or the body starts
  std::size_t header_bytes_{0};
  std::size_t body_bytes_{0};
  int empty_lines_{0};  // before the request line
  bool expect_continue_{false};
  Phase phase_{Phase::RequestLine};
  Status status_{Status::NeedMore};
  HttpRequest request_;
  HttpError error_;
};

// Decodes a query string ("since=5&max=10"): parameters in order, '+' as a
// space and %XX escapes decoded. Either the parameters or a one-line reason
// (a malformed escape).
using QueryParameters = std::vector<std::pair<std::string, std::string>>;
std::variant<QueryParameters, std::string> decode_query(std::string_view query);

// The reason phrase of a status code ("Not Found").
std::string_view status_text(int status) noexcept;

}  // namespace gearshift::serve
