#include "gearshift/serve/http_request.hpp"

#include <algorithm>
#include <limits>

#include <fmt/format.h>

#include "gearshift/core/text.hpp"
#include "gearshift/serve/printable.hpp"

namespace gearshift::serve {
namespace {

// Empty lines a client may send before a request line (RFC 9112 2.2: some
// send a CRLF after a POST body); more is not a client but noise.
constexpr int kMaxLeadingEmptyLines = 4;
constexpr std::size_t kMaxMethodBytes = 32;

bool is_token_char(char c) noexcept {
  if ((c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z')) {
    return true;
  }
  constexpr std::string_view kSymbols = "!#$%&'*+-.^_`|~";
  return kSymbols.find(c) != std::string_view::npos;
}

bool is_token(std::string_view text) noexcept {
  return !text.empty() && std::all_of(text.begin(), text.end(), is_token_char);
}

// A control character of a header value: everything below 0x20 but the
// horizontal tab, and DEL (RFC 9110 5.5: field-vchar, SP, HTAB, obs-text).
bool is_value_control(char c) noexcept {
  const auto byte = static_cast<unsigned char>(c);
  return (byte < 0x20 && c != '\t') || byte == 0x7f;
}

bool equals_ignoring_case(std::string_view a, std::string_view b) noexcept {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           const auto lower = [](char c) {
             return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
           };
           return lower(x) == lower(y);
         });
}

std::string_view trim_blanks(std::string_view text) noexcept {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) {
    text.remove_prefix(1);
  }
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) {
    text.remove_suffix(1);
  }
  return text;
}

// Whether a comma-separated header value lists `token` (case-insensitive).
bool lists_token(std::string_view value, std::string_view token) {
  const std::vector<std::string_view> pieces = split(value, ',');
  return std::any_of(pieces.begin(), pieces.end(), [token](std::string_view piece) {
    return equals_ignoring_case(trim_blanks(piece), token);
  });
}

// A decimal Content-Length, saturating at the largest std::size_t; nullopt
// when it is not one.
std::optional<std::size_t> decimal_length(std::string_view text) noexcept {
  if (text.empty()) {
    return std::nullopt;
  }
  constexpr std::size_t kMax = std::numeric_limits<std::size_t>::max();
  std::size_t value = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') {
      return std::nullopt;
    }
    const auto digit = static_cast<std::size_t>(c - '0');
    value = value > (kMax - digit) / 10 ? kMax : value * 10 + digit;
  }
  return value;
}

std::string size_text(std::size_t bytes) {
  constexpr std::size_t kKiB = 1024;
  return bytes % kKiB == 0 ? fmt::format("{} KiB", bytes / kKiB) : fmt::format("{} bytes", bytes);
}

int hex_digit(char c) noexcept {
  if (c >= '0' && c <= '9') {
    return c - '0';
  }
  if (c >= 'a' && c <= 'f') {
    return c - 'a' + 10;
  }
  if (c >= 'A' && c <= 'F') {
    return c - 'A' + 10;
  }
  return -1;
}

// '+' as a space and %XX escapes decoded; nullopt on a malformed escape.
std::optional<std::string> decode_component(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '+') {
      out.push_back(' ');
    } else if (c != '%') {
      out.push_back(c);
    } else {
      if (i + 2 >= text.size()) {
        return std::nullopt;
      }
      const int high = hex_digit(text[i + 1]);
      const int low = hex_digit(text[i + 2]);
      if (high < 0 || low < 0) {
        return std::nullopt;
      }
      out.push_back(static_cast<char>(high * 16 + low));
      i += 2;
    }
  }
  return out;
}

}  // namespace

std::optional<std::string_view> HttpRequest::header(std::string_view name) const {
  for (const HttpHeader& h : headers) {
    if (equals_ignoring_case(h.name, name)) {
      return std::string_view(h.value);
    }
  }
  return std::nullopt;
}

std::size_t HttpRequest::header_count(std::string_view name) const {
  return static_cast<std::size_t>(
      std::count_if(headers.begin(), headers.end(),
                    [name](const HttpHeader& h) { return equals_ignoring_case(h.name, name); }));
}

bool HttpRequest::keep_alive() const {
  bool close = false;
  bool keep = false;
  for (const HttpHeader& h : headers) {
    if (equals_ignoring_case(h.name, "Connection")) {
      close = close || lists_token(h.value, "close");
      keep = keep || lists_token(h.value, "keep-alive");
    }
  }
  if (close) {
    return false;
  }
  return minor_version >= 1 || keep;
}

HttpRequestParser::HttpRequestParser(HttpLimits limits) : limits_(limits) {}

HttpRequestParser::Status HttpRequestParser::feed(std::string_view bytes) {
  if (status_ == Status::Failed) {
    return status_;
  }
  buffer_.append(bytes);
  parse();
  return status_;
}

bool HttpRequestParser::in_request() const noexcept {
  return phase_ != Phase::RequestLine || position_ < buffer_.size();
}

bool HttpRequestParser::awaits_continue() const noexcept {
  return expect_continue_ && phase_ == Phase::Body && status_ == Status::NeedMore;
}

HttpRequest HttpRequestParser::take() {
  HttpRequest done = std::move(request_);
  request_ = HttpRequest{};
  buffer_.erase(0, position_);
  position_ = 0;
  header_bytes_ = 0;
  body_bytes_ = 0;
  empty_lines_ = 0;
  expect_continue_ = false;
  phase_ = Phase::RequestLine;
  status_ = Status::NeedMore;
  parse();
  return done;
}

void HttpRequestParser::fail(int status, std::string reason) {
  status_ = Status::Failed;
  error_ = HttpError{status, std::move(reason)};
}

void HttpRequestParser::parse() {
  while (status_ == Status::NeedMore) {
    if (phase_ == Phase::Done) {
      return;
    }
    if (phase_ == Phase::Body) {
      if (buffer_.size() - position_ < body_bytes_) {
        return;
      }
      request_.body = buffer_.substr(position_, body_bytes_);
      position_ += body_bytes_;
      phase_ = Phase::Done;
      status_ = Status::Complete;
      return;
    }
    const std::size_t line_feed = buffer_.find('\n', position_);
    if (line_feed == std::string::npos) {
      // The line so far already breaks a limit: refuse now, not at its end.
      const std::size_t pending = buffer_.size() - position_;
      // (+1: room for the CR of a line of exactly the limit.)
      if (phase_ == Phase::RequestLine && pending > limits_.max_request_line_bytes + 1) {
        fail(414,
             fmt::format("request line longer than {}", size_text(limits_.max_request_line_bytes)));
      } else if (phase_ == Phase::Headers && header_bytes_ + pending > limits_.max_header_bytes) {
        fail(431, fmt::format("headers larger than {}", size_text(limits_.max_header_bytes)));
      }
      return;
    }
    if (line_feed == position_ || buffer_[line_feed - 1] != '\r') {
      fail(400, "a line of the request head does not end in CRLF");
      return;
    }
    const std::string_view line(buffer_.data() + position_, line_feed - 1 - position_);
    const std::size_t line_bytes = line_feed + 1 - position_;
    position_ = line_feed + 1;
    if (phase_ == Phase::RequestLine) {
      if (line.empty()) {
        if (++empty_lines_ > kMaxLeadingEmptyLines) {
          fail(400, "empty lines instead of a request line");
        }
        continue;
      }
      if (line.size() > limits_.max_request_line_bytes) {
        fail(414,
             fmt::format("request line longer than {}", size_text(limits_.max_request_line_bytes)));
        return;
      }
      if (parse_request_line(line)) {
        phase_ = Phase::Headers;
      }
      continue;
    }
    header_bytes_ += line_bytes;
    if (header_bytes_ > limits_.max_header_bytes) {
      fail(431, fmt::format("headers larger than {}", size_text(limits_.max_header_bytes)));
      return;
    }
    if (line.empty()) {
      if (finish_head()) {
        phase_ = Phase::Body;
      }
      continue;
    }
    if (request_.headers.size() >= limits_.max_header_count) {
      fail(431, fmt::format("more than {} headers", limits_.max_header_count));
      return;
    }
    (void)parse_header_line(line);
  }
}

bool HttpRequestParser::parse_request_line(std::string_view line) {
  const auto control = std::find_if(line.begin(), line.end(), [](char c) {
    const auto byte = static_cast<unsigned char>(c);
    return byte < 0x20 || byte >= 0x7f;
  });
  if (control != line.end()) {
    fail(400, "request line: contains a control character or a byte outside ASCII");
    return false;
  }
  const std::vector<std::string_view> parts = split(line, ' ');
  if (parts.size() != 3) {
    fail(400, "request line: expected METHOD /path HTTP/1.1");
    return false;
  }
  const std::string_view method = parts[0];
  const std::string_view target = parts[1];
  const std::string_view version = parts[2];
  if (!is_token(method) || method.size() > kMaxMethodBytes) {
    fail(400, "request line: expected a method name (GET, POST, ...)");
    return false;
  }
  if (version.size() != 8 || version.substr(0, 5) != "HTTP/" || version[6] != '.' ||
      version[5] < '0' || version[5] > '9' || version[7] < '0' || version[7] > '9') {
    fail(400, "request line: expected HTTP/1.1 as the version");
    return false;
  }
  if (version[5] != '1') {
    fail(505, fmt::format("{} is not supported (expected HTTP/1.1)", version));
    return false;
  }
  if (target.empty() || target.front() != '/') {
    fail(400, "request target: expected a path starting with '/'");
    return false;
  }
  request_.method = std::string(method);
  request_.target = std::string(target);
  const std::size_t question = target.find('?');
  request_.path = std::string(target.substr(0, question));
  request_.query =
      question == std::string_view::npos ? std::string() : std::string(target.substr(question + 1));
  request_.minor_version = version[7] == '0' ? 0 : 1;
  return true;
}

bool HttpRequestParser::parse_header_line(std::string_view line) {
  if (line.front() == ' ' || line.front() == '\t') {
    fail(400, "headers: folded header lines are not accepted");
    return false;
  }
  const std::size_t colon = line.find(':');
  if (colon == std::string_view::npos) {
    fail(400, "headers: a header line without ':'");
    return false;
  }
  const std::string_view name = line.substr(0, colon);
  if (!is_token(name)) {
    fail(400,
         "headers: a header name with a space, a control character or another byte that is "
         "not allowed in a name");
    return false;
  }
  const std::string_view value = trim_blanks(line.substr(colon + 1));
  if (std::any_of(value.begin(), value.end(), is_value_control)) {
    fail(400, fmt::format("header {}: the value contains a control character", printable(name)));
    return false;
  }
  request_.headers.push_back(HttpHeader{std::string(name), std::string(value)});
  return true;
}

bool HttpRequestParser::finish_head() {
  const std::size_t hosts = request_.header_count("Host");
  if (hosts > 1) {
    fail(400, "more than one Host header");
    return false;
  }
  if (hosts == 0 && request_.minor_version >= 1) {
    fail(400, "a Host header is required (HTTP/1.1)");
    return false;
  }
  if (request_.header_count("Transfer-Encoding") > 0) {
    fail(411, "a body needs a Content-Length (chunked bodies are not accepted)");
    return false;
  }
  std::optional<std::size_t> length;
  for (const HttpHeader& h : request_.headers) {
    if (!equals_ignoring_case(h.name, "Content-Length")) {
      continue;
    }
    // A list of equal values ("5, 5") is one length (RFC 9110 8.6).
    for (const std::string_view piece : split(h.value, ',')) {
      const std::string_view text = trim_blanks(piece);
      const std::optional<std::size_t> value = decimal_length(text);
      if (!value) {
        fail(400, fmt::format("Content-Length: expected a decimal number of bytes, got '{}'",
                              printable(text, 24)));
        return false;
      }
      if (length && *length != *value) {
        fail(400, fmt::format("two different Content-Length values ({} and {})",
                              printable(std::to_string(*length), 24),
                              printable(std::to_string(*value), 24)));
        return false;
      }
      length = value;
    }
  }
  body_bytes_ = length.value_or(0);
  if (body_bytes_ > limits_.max_body_bytes) {
    fail(413, fmt::format("body larger than {}", size_text(limits_.max_body_bytes)));
    return false;
  }
  const std::optional<std::string_view> expect = request_.header("Expect");
  expect_continue_ = expect && body_bytes_ > 0 && equals_ignoring_case(*expect, "100-continue");
  return true;
}

std::variant<QueryParameters, std::string> decode_query(std::string_view query) {
  QueryParameters parameters;
  for (const std::string_view piece : split(query, '&')) {
    if (piece.empty()) {
      continue;
    }
    const std::size_t equals = piece.find('=');
    const std::optional<std::string> name = decode_component(piece.substr(0, equals));
    const std::optional<std::string> value = decode_component(
        equals == std::string_view::npos ? std::string_view() : piece.substr(equals + 1));
    if (!name || !value) {
      return std::string("query: a malformed %-escape (expected % and two hex digits)");
    }
    parameters.emplace_back(*name, *value);
  }
  return parameters;
}

std::string_view status_text(int status) noexcept {
  switch (status) {
    case 100:
      return "Continue";
    case 200:
      return "OK";
    case 400:
      return "Bad Request";
    case 403:
      return "Forbidden";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 408:
      return "Request Timeout";
    case 409:
      return "Conflict";
    case 411:
      return "Length Required";
    case 413:
      return "Content Too Large";
    case 414:
      return "URI Too Long";
    case 421:
      return "Misdirected Request";
    case 431:
      return "Request Header Fields Too Large";
    case 500:
      return "Internal Server Error";
    case 503:
      return "Service Unavailable";
    case 505:
      return "HTTP Version Not Supported";
    default:
      return "Unknown";
  }
}

}  // namespace gearshift::serve
