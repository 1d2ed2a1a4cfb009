// Small helpers for parsing user text (specs, CSV fields): trimming and
// splitting into views of the original. Off the tick only (split allocates).
#pragma once

#include <cstddef>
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

}  // namespace gearshift
