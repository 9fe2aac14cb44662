// Rendering (SPEC.md §6): the scene as the integrators see it — camera, lights, sky,
// materials, render volumes and Embree geometry — and the film they fill. render/ reads
// baked grids and geometry, never scene files (scene/ builds a RenderScene).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <worldgen/core/math.h>
#include <worldgen/core/progress.h>
#include <worldgen/geometry/geometry.h>
#include <worldgen/volume/render_volume.h>

namespace wg::render {

/// @brief Pinhole camera; `fov` vertical in degrees.
struct Camera {
  Vec3f position{0, 0, 0}, look_at{0, 0, 1}, up{0, 1, 0};
  float fov = 45.0f;
  int width = 640, height = 360;
  /// @brief Unit direction through film point (px, py) in pixels (0, 0 = top-left corner).
  Vec3f direction(float px, float py) const;
};

struct Light {
  enum class Kind { Sun, Point } kind = Kind::Sun;
  Vec3f direction{0, 1, 0};  ///< sun: unit, toward the light
  Vec3f position;            ///< point
  Vec3f power{1, 1, 1};      ///< sun: irradiance (W/m²); point: intensity (W/sr)
};

struct Sky {
  Vec3f zenith{0.25f, 0.45f, 0.9f}, horizon{0.7f, 0.8f, 0.95f};
  /// @brief Radiance arriving from direction d (toward the sky).
  Vec3f radiance(const Vec3f& d) const;
  /// @brief Mean radiance over the upper hemisphere, cosine-weighted (the ambient term).
  Vec3f ambient() const;
};

/// @brief Optical and surface properties of one material (SPEC §6; SCENE-FORMAT [[material]]).
struct Material {
  Vec3f color{0.8f, 0.8f, 0.8f};
  float kd = 1, ks = 0, shininess = 32, kr = 0, kt = 0, ior = 1.5f;
  float sigma_s = 0, sigma_a = 0, g = 0;
  Vec3f emission{0, 0, 0};
  float sigma_t() const { return sigma_s + sigma_a; }
};

struct RenderScene {
  Camera camera;
  Sky sky;
  std::vector<Light> lights;
  std::vector<Material> materials;
  std::vector<std::unique_ptr<volume::RenderVolume>> volumes;
  std::unique_ptr<geometry::GeometryScene> geometry;
};

struct RenderSettings {
  int spp = 4;
  int max_depth = 8;  ///< Mitsuba's counting: 1 = emitters and sky seen directly, 2 = direct light, −1 = unlimited
  uint64_t seed = 0;
  bool aov_depth = false, aov_transmittance = false;
  /// @brief Edge of the light-transmittance cache cells in voxels (0 = automatic).
  int light_cache_cell = 0;
  Progress progress;
};

struct Film {
  int width = 0, height = 0;
  std::vector<float> rgb;            ///< linear radiance, 3 per pixel, row 0 at the top
  std::vector<float> depth;          ///< distance to the first surface (0 where none), if asked
  std::vector<float> transmittance;  ///< camera-ray transmittance to the first surface or the sky, if asked
};

struct RenderStats {
  double seconds = 0, cache_seconds = 0;
  uint64_t camera_rays = 0, shadow_rays = 0, secondary_rays = 0, cache_rays = 0;
  double volume_seconds = 0, geometry_seconds = 0;  ///< time in volume marching and in Embree (sampled)
};

/// @brief The paper's hybrid ray tracer (Sobierajski & Kaufman; Krüger's transport):
/// I = I_v + τ·I_s with single scattering toward every light, Whitted surfaces, iso-surfaces
/// inside volumes. Deterministic: same seed → same image whatever the thread count.
Film render_raycast(const RenderScene& scene, const RenderSettings& settings, RenderStats& stats);

/// @brief Henyey–Greenstein phase function, normalised over the sphere; cos_theta between
/// the propagation directions of incident and scattered light.
inline float henyey_greenstein(float cos_theta, float g) {
  const float d = 1.0f + g * g - 2.0f * g * cos_theta;
  return (1.0f - g * g) / (4.0f * float(kPi) * d * std::sqrt(d));
}

}  // namespace wg::render
