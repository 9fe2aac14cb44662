// `worldgen render`: bake the scene's volumes (no separate build step needed), make the
// render scene (NanoVDB volumes, Embree objects, lights, camera, materials), run the
// integrator and write the image (and AOVs) atomically.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <worldgen/core/progress.h>
#include <worldgen/render/render.h>
#include <worldgen/scene/build.h>
#include <worldgen/scene/scene.h>

namespace wg::scene {

struct RenderOptions {
  std::filesystem::path image;             ///< .png (sRGB) or .exr (linear)
  std::optional<std::string> integrator;   ///< overrides render.integrator
  std::optional<int> spp, width, height;   ///< override render.spp, camera.width/height
  std::optional<uint64_t> seed;            ///< overrides world.seed for the sampler
  std::vector<std::string> aovs;           ///< "depth", "transmittance": IMAGE_<aov>.exr
  int light_cache_cell = 0;                ///< voxels per light-cache cell (0 = automatic)
  Progress progress;
  std::function<void(const std::string&)> log;
};

struct RenderReport {
  std::string scene, image, integrator;
  int width = 0, height = 0, spp = 0;
  double seconds = 0, bake_seconds = 0, setup_seconds = 0;
  render::RenderStats stats;
  std::vector<std::string> files;
  std::string to_json() const;
  uint64_t rays() const { return stats.camera_rays + stats.shadow_rays + stats.secondary_rays + stats.cache_rays; }
};

/// @brief Validates the options (exit-2 errors name the option), then renders.
RenderReport render(const Scene& scene, const RenderOptions& options);

/// @brief The render scene of a baked world: camera, sky, lights, materials, NanoVDB
/// volumes and Embree objects (meshes read from disk, terrain meshes from the terrains).
render::RenderScene make_render_scene(const Scene& scene, const World& world);

}  // namespace wg::scene
