// Light transmittance caches for single scattering (internal to render/): per medium volume
// and per light, the transmittance toward the light — through every volume and the geometry —
// at the centres of coarse cells covering the volume's media, read back trilinearly. It
// replaces a shadow ray per voxel step by one per cell (a deep shadow map in volume form).
#pragma once

#include <vector>

#include <worldgen/render/render.h>

namespace wg::render {

/// @brief Transmittance from p along unit dir over (0, tmax): 0 if geometry or a solid voxel
/// blocks, else exp(−Σ optical depth of every volume). Callers offset p off surfaces.
float transmittance(const RenderScene& scene, const std::vector<float>& sigma_t, const Vec3f& p, const Vec3f& dir, float tmax);

/// @brief Direction and irradiance of light `l` as seen from p; `dist` is ∞ for the sun.
inline void light_at(const Light& l, const Vec3f& p, Vec3f& dir, Vec3f& irradiance, float& dist) {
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

class LightCache {
 public:
  /// @brief Builds the caches of every medium volume for every light and for the sky's
  /// ambient light (straight up, the last entry). Parallel; deterministic.
  LightCache(const RenderScene& scene, const std::vector<float>& sigma_t, int cell, RenderStats& stats);
  /// @brief Transmittance toward light l (l = light count: the sky) at world point p in volume v.
  float lookup(size_t volume, size_t light, const Vec3f& p) const;
  size_t cells() const;

 private:
  struct Grid {
    Vec3f origin;   // world position of cell (0, 0, 0)'s centre
    float inv_cell = 1, cell = 1;
    Vec3i dims;
    std::vector<float> t;  // per light, dims.x·dims.y·dims.z each
  };
  std::vector<Grid> m_grids;  // per volume (empty dims where the volume has no media)
  size_t m_lights = 0;
};

}  // namespace wg::render
