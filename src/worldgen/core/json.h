// JSON text for the reports (--report, the simulation's frame logs): string escaping.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include <fmt/format.h>

namespace wg {

/// @brief `s` as the inside of a JSON string: quotes, backslashes and control characters escaped.
inline std::string json_escape(std::string_view s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\', o += c;
    else if (c == '\n') o += "\\n";
    else if (uint8_t(c) < 0x20) o += fmt::format("\\u{:04x}", int(c));
    else o += c;
  }
  return o;
}

}  // namespace wg
