// Bounded, printable messages. Text that comes from an input file or a dependency (a token of
// a mesh, OpenVDB's or OIIO's error text, a TOML parser's description) is quoted through
// quote(): control characters and invalid UTF-8 escaped as \xNN, cut to kQuoteMax bytes.
// Whatever the program prints as a message goes through printable() at the place it is
// printed (the command line's error handler, the Python module's exceptions): control
// characters other than newline escaped, cut to kMessageMax bytes. So no message is longer
// than kMessageMax + a short marker, whatever the input (docs/decisions.md 55).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace wg {

inline constexpr size_t kQuoteMax = 200;     ///< bytes of outside text quoted in a message
inline constexpr size_t kMessageMax = 1000;  ///< bytes of a whole message as printed

/// @brief `s` with every control character (newline included) and every byte of invalid
/// UTF-8 written as \xNN, cut at `max` bytes (whole characters) with "… (N more bytes)".
std::string quote(std::string_view s, size_t max = kQuoteMax);

/// @brief As quote(), but newlines and tabs are kept (a message may span lines) and the cut
/// is at kMessageMax.
std::string printable(std::string_view s, size_t max = kMessageMax);

}  // namespace wg
