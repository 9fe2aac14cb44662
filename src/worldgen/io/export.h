// How exported files are oriented for other tools: our world is y-up and right-handed (as
// Houdini's); Blender's is z-up and right-handed. Going to z up turns the world +90° about x,
// (x, y, z) → (x, −z, y), as Blender's own glTF importer does with y-up files.
#pragma once

#include <string_view>

#include <worldgen/core/math.h>

namespace wg::io {

enum class UpAxis { Y, Z };

inline UpAxis parse_up_axis(std::string_view s) { return s == "z" ? UpAxis::Z : UpAxis::Y; }

/// @brief A point or direction of our frame in the file's.
template <typename T>
constexpr Vec3<T> to_file_frame(const Vec3<T>& p, UpAxis up) {
  return up == UpAxis::Z ? Vec3<T>(p.x, -p.z, p.y) : p;
}

}  // namespace wg::io
