// Delta lights (SPEC.md §6): the sun, a directional light given by the irradiance it puts
// on a surface facing it, and point lights of a radiant intensity with 1/r² falloff.
#pragma once

#include <worldgen/core/math.h>
#include <worldgen/render/color.h>

namespace wg::render {

struct Light {
  enum class Kind { Sun, Point } kind = Kind::Sun;
  Vec3f direction{0, 1, 0};  ///< sun: unit, toward the light
  Vec3f position;            ///< point
  Rgb power{1, 1, 1};        ///< sun: irradiance (W/m²); point: intensity (W/sr)
};

/// @brief Direction toward light `l` from p, the irradiance it delivers on a surface facing
/// it there, and the distance to it (1e30 for the sun).
inline void light_at(const Light& l, const Vec3f& p, Vec3f& dir, Rgb& irradiance, float& dist) {
  if (l.kind == Light::Kind::Sun) {
    dir = l.direction;
    irradiance = l.power;
    dist = 1e30f;
  } else {
    const Vec3f v = l.position - p;
    dist = length(v);
    dir = v / dist;
    irradiance = l.power / (dist * dist);
  }
}

}  // namespace wg::render
