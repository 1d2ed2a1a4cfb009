#include "gearshift/serve/printable.hpp"

namespace gearshift::serve {

std::string printable(std::string_view text, std::size_t max_bytes) {
  std::string out;
  std::size_t end = text.size();
  const bool cut = end > max_bytes;
  if (cut) {
    end = max_bytes;
    // Back up to the first byte of a UTF-8 sequence (not a 10xxxxxx byte).
    while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0U) == 0x80U) {
      --end;
    }
  }
  out.reserve(end + 3);
  for (std::size_t i = 0; i < end; ++i) {
    const auto byte = static_cast<unsigned char>(text[i]);
    out.push_back(byte < 0x20 || byte == 0x7f ? '?' : text[i]);
  }
  if (cut) {
    out += "...";
  }
  return out;
}

}  // namespace gearshift::serve
