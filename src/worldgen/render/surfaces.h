// Surfaces along a ray (SPEC.md §6): Embree geometry and the iso-surfaces inside volumes
// (solids; water, a dielectric boundary), as both integrators and the AOVs find them.
#pragma once

#include <worldgen/render/render_scene.h>
#include <worldgen/volume/render_volume.h>

namespace wg::render {

struct SurfaceInteraction {
  float t = 0.0f;
  Vec3f p, n;             ///< point and outward unit normal (as authored, not flipped)
  int32_t material = -1;  ///< -1: nothing hit
  bool water = false;     ///< a water iso-surface: the dielectric boundary of a water medium
  float offset = 0.0f;    ///< distance to move off the surface for rays leaving it
  bool hit() const { return material >= 0; }
};

/// @brief The nearest surface on (tmin, tmax) along o + t·d: geometry, and each volume's
/// first crossing (entering a solid; entering water, or leaving it if `inside_water`).
SurfaceInteraction find_surface(const RenderScene& scene, const Vec3f& o, const Vec3f& d, float tmin, float tmax, bool inside_water,
                                volume::Filter filter);

/// @brief Whether a surface (any geometry, a solid, a water boundary) lies on (0, tmax).
bool surface_between(const RenderScene& scene, const Vec3f& o, const Vec3f& d, float tmax, bool inside_water, volume::Filter filter);

}  // namespace wg::render
