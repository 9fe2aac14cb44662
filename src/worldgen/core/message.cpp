#include <worldgen/core/message.h>

#include <fmt/format.h>

namespace wg {

namespace {

// Length of the valid UTF-8 sequence starting at s[i], 0 if it is not one (overlong forms,
// surrogates and code points above U+10FFFF are invalid).
size_t utf8_length(std::string_view s, size_t i) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned c = b(i);
  if (c < 0x80) return 1;
  size_t n = 0;
  unsigned lo = 0x80, hi = 0xBF;
  if (c >= 0xC2 && c <= 0xDF) n = 2;
  else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (size_t k = 2; k < n; ++k)
    if (b(i + k) < 0x80 || b(i + k) > 0xBF) return 0;
  return n;
}

std::string clean(std::string_view s, size_t max, bool keep_lines) {
  std::string out;
  out.reserve(std::min(s.size(), max) + 32);
  size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    const size_t n = utf8_length(s, i);
    std::string piece;
    if (n == 0 || c == 0x7F || (c < 0x20 && !(keep_lines && (c == '\n' || c == '\t'))))
      piece = fmt::format("\\x{:02x}", c);
    else
      piece.assign(s.substr(i, n));
    if (out.size() + piece.size() > max) break;
    out += piece;
    i += n == 0 ? 1 : n;
  }
  if (i < s.size()) out += fmt::format("… ({} more bytes)", s.size() - i);
  return out;
}

}  // namespace

std::string quote(std::string_view s, size_t max) { return clean(s, max, false); }

std::string printable(std::string_view s, size_t max) { return clean(s, max, true); }

}  // namespace wg
