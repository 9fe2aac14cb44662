// What a render produces: the image (linear radiance, averaged over the samples taken), its
// optional AOVs, and the figures of how it was made.
#pragma once

#include <cstdint>
#include <vector>

namespace wg::render {

/// @brief A box of pixels [x0, x1) × [y0, y1) of the camera's image, row 0 at the top;
/// empty (x1 ≤ x0): the whole image.
struct PixelWindow {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};

struct Film {
  int width = 0, height = 0;         ///< of the pixels held: the window's, or the camera's image
  int x0 = 0, y0 = 0;                ///< where they sit in the camera's image (a window's corner)
  int spp = 0;                       ///< samples per pixel averaged in
  std::vector<float> rgb;            ///< linear radiance, 3 per pixel, row 0 at the top
  std::vector<float> depth;          ///< distance to the first surface (0 where none), if asked
  std::vector<float> transmittance;  ///< camera-ray transmittance to the first surface or the sky, if asked
};

struct RenderStats {
  double seconds = 0, cache_seconds = 0;  ///< whole render; building caches and majorants
  int spp = 0, passes = 0;
  bool interrupted = false;  ///< stopped by the cancel hook after `spp` samples
  uint64_t camera_rays = 0, shadow_rays = 0, secondary_rays = 0, cache_rays = 0;
  double volume_seconds = 0, geometry_seconds = 0;  ///< raycast: time in volume marching and in Embree
  // volpath: where the time goes
  uint64_t scatter_events = 0;   ///< real collisions in media that scattered
  uint64_t surface_events = 0;   ///< surface bounces
  uint64_t tracking_steps = 0;   ///< tentative collisions (delta and ratio tracking)
  uint64_t null_collisions = 0;  ///< free-flight collisions that were null (the majorant's slack)
  double tightness_sum = 0;      ///< Σ σ_t/σ̄ over tentative collisions: / tracking_steps = majorant tightness
  uint64_t majorant_segments = 0;
  uint64_t memory_bytes = 0;     ///< caches, majorants and film, counted against the budget
  uint64_t rays() const { return camera_rays + shadow_rays + secondary_rays + cache_rays; }
};

}  // namespace wg::render
