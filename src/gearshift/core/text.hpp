// Small helpers for user text: trimming and splitting specs and CSV fields
// into views of the original, messages kept on one line, and numbers for
// printing. Off the tick only
// (split allocates).
#pragma once

#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace gearshift {

// `text` without leading and trailing blanks (space, tab, CR, LF).
inline std::string_view trim(std::string_view text) noexcept {
  constexpr std::string_view kBlank = " \t\r\n";
  const std::size_t first = text.find_first_not_of(kBlank);
  if (first == std::string_view::npos) {
    return {};
  }
  return text.substr(first, text.find_last_not_of(kBlank) - first + 1);
}

// The pieces between separators (an empty text gives one empty piece).
inline std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> pieces;
  std::size_t begin = 0;
  while (true) {
    const std::size_t end = text.find(separator, begin);
    if (end == std::string_view::npos) {
      pieces.push_back(text.substr(begin));
      return pieces;
    }
    pieces.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
}

// Keeps every message or comment line on one line: control characters from
// user text (a quoted value, a parser message, a command line) become spaces.
inline std::string one_line(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      c = ' ';
    }
  }
  return out;
}

// The first line of a message (an exception's what() may carry more): what
// the CLI prints after "gearshift: error: " and the Python module raises.
inline std::string first_line(std::string text) {
  if (const auto newline = text.find('\n'); newline != std::string::npos) {
    text.resize(newline);
  }
  return text;
}

// `value` for printing with `decimals` decimals: one that rounds to zero is
// 0, so that it prints as "+0.00" or "0.00", never "-0.00".
inline double printable(double value, int decimals) noexcept {
  const double scale = std::pow(10.0, decimals);
  return std::round(value * scale) == 0.0 ? 0.0 : value;
}

}  // namespace gearshift
