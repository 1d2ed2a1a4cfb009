// Text from a request made fit for a one-line message (an error answer):
// used wherever a client's bytes are echoed back.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace gearshift::serve {

// `text` with control characters replaced by '?', cut to `max_bytes` (at a
// UTF-8 character boundary) with "..." appended.
std::string printable(std::string_view text, std::size_t max_bytes = 64);

}  // namespace gearshift::serve
