// Radiometric values per RGB channel (SPEC.md §6a: three independent bands, linear RGB).
// An `Rgb` is the math module's Vec3f; these helpers name what the renderer does with it.
#pragma once

#include <algorithm>
#include <cmath>

#include <worldgen/core/math.h>

namespace wg::render {

using Rgb = Vec3f;

inline float average(const Rgb& c) { return (c.x + c.y + c.z) * (1.0f / 3.0f); }
inline float max_channel(const Rgb& c) { return std::max({c.x, c.y, c.z}); }
inline float min_channel(const Rgb& c) { return std::min({c.x, c.y, c.z}); }
/// @brief Rec. 709 luminance of linear RGB.
inline float luminance(const Rgb& c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }
inline bool is_black(const Rgb& c) { return c.x == 0.0f && c.y == 0.0f && c.z == 0.0f; }
inline Rgb exp(const Rgb& c) { return {std::exp(c.x), std::exp(c.y), std::exp(c.z)}; }
inline Rgb safe_div(const Rgb& a, const Rgb& b) {
  return {b.x != 0.0f ? a.x / b.x : 0.0f, b.y != 0.0f ? a.y / b.y : 0.0f, b.z != 0.0f ? a.z / b.z : 0.0f};
}
inline bool is_finite(const Rgb& c) { return std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z); }

}  // namespace wg::render
