// Helpers for tests of one-line input errors ("FILE:LINE: key.path: what").
#pragma once

#include <algorithm>
#include <cctype>
#include <string>
#include <string_view>

namespace gearshift::testing_support {

// `message` with the line number after `origin` taken out ("bad.toml:12: key"
// -> "bad.toml: key"), for cases that check the key path and the text; the
// line itself is checked where it is the point.
inline std::string without_line(const std::string& message, const std::string& origin) {
  if (message.rfind(origin + ":", 0) != 0) {
    return message;
  }
  std::size_t end = origin.size() + 1;
  while (end < message.size() && std::isdigit(static_cast<unsigned char>(message[end])) != 0) {
    ++end;
  }
  if (end == origin.size() + 1 || message.compare(end, 2, ": ") != 0) {
    return message;
  }
  return origin + message.substr(end);
}

// The 1-based line of the first occurrence of `needle` in `text` (0: absent).
inline int line_of(std::string_view text, std::string_view needle) {
  const std::size_t at = text.find(needle);
  if (at == std::string_view::npos) {
    return 0;
  }
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

}  // namespace gearshift::testing_support
