// `worldgen render`: a render job over a scene file — bake the scene's volumes (no separate
// build step needed), make the render scene (NanoVDB volumes, Embree objects, lights,
// camera, materials) within the memory budget, run the integrator progressively and write
// the image (and AOVs) atomically, every few seconds while it refines and at the end.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <worldgen/core/progress.h>
#include <worldgen/render/film.h>
#include <worldgen/render/render_scene.h>
#include <worldgen/scene/build.h>
#include <worldgen/scene/scene.h>

namespace wg::scene {

struct RenderOptions {
  std::filesystem::path image;             ///< .png (sRGB) or .exr (linear); empty with film_out: no file
  render::Film* film_out = nullptr;        ///< where set: receives the final film (linear radiance)
  std::optional<std::string> integrator;   ///< overrides render.integrator
  std::optional<int> spp, width, height;   ///< override render.spp, camera.width/height
  std::optional<double> time;              ///< overrides render.time: seconds of sampling
  std::optional<uint64_t> seed;            ///< overrides world.seed for the sampler
  std::optional<render::PixelWindow> window;  ///< only these pixels: the image (or film) is the window's
  std::vector<std::string> aovs;           ///< "depth", "transmittance": IMAGE_<aov>.exr
  int light_cache_cell = 0;                ///< voxels per light-cache cell (0 = automatic)
  double checkpoint_seconds = 5.0;         ///< write the image so far this often (0 = only at the end)
  Progress progress;
  std::function<void(const std::string&)> log;
};

struct RenderReport {
  std::string scene, image, integrator;
  int width = 0, height = 0, spp = 0;  ///< spp: samples per pixel reached
  int spp_asked = 0;
  double time_limit = 0;
  double seconds = 0, bake_seconds = 0, setup_seconds = 0;
  render::RenderStats stats;
  std::optional<double> exposure_ev;  ///< the PNG's exposure (the auto exposure's choice where asked); none for EXR
  std::vector<std::string> files;
  std::string to_json() const;
  uint64_t rays() const { return stats.rays(); }
  double rays_per_second() const { return stats.seconds > 0 ? double(rays()) / stats.seconds : 0.0; }
};

/// @brief What the options resolve to, once checked.
struct RenderChecked {
  std::string integrator;
  double time_limit = 0;
  int spp = 0, width = 0, height = 0;  ///< width, height: the camera's image (a window lies in it)
  bool aov_depth = false, aov_transmittance = false;
};

/// @brief Checks the options against the scene without baking anything (InputError names the
/// option and its range; BudgetError for a film above the budget).
RenderChecked check_render_options(const Scene& scene, const RenderOptions& options);

/// @brief Validates the options (exit-2 errors name the option), then renders. A render
/// cancelled through the progress hook after its first pass still writes the image of the
/// passes done and reports `stats.interrupted`.
RenderReport render(const Scene& scene, const RenderOptions& options);

/// @brief Writes a film as `worldgen render` does, all files atomically: IMAGE (.png: the
/// scene's exposure — automatic from this film where asked, stored in *exposure_ev — and tone
/// curve, sRGB; .exr: linear radiance) and IMAGE_depth.exr / IMAGE_transmittance.exr for the
/// AOVs the film holds. Returns the files' names.
std::vector<std::string> write_render_outputs(const Scene& scene, const std::filesystem::path& image, const render::Film& film,
                                              std::optional<double>* exposure_ev = nullptr);

/// @brief A scene baked, its render scene made and its integrator's caches built once, then
/// rendered window by window: the windows of one image rendered in any processes assemble
/// into exactly the pixels of `render()` (the random streams follow each pixel's place in
/// the whole image). For tiles on a cluster (worldgen.dask): fixed samples, no time limit.
class RenderSession {
 public:
  /// @brief As render() validates and prepares (options.image and options.window unused).
  RenderSession(const Scene& scene, const RenderOptions& options);
  ~RenderSession();
  RenderSession(const RenderSession&) = delete;
  RenderSession& operator=(const RenderSession&) = delete;
  int width() const;
  int height() const;
  /// @brief The report of the preparation: integrator, spp asked, bake and setup seconds.
  const RenderReport& setup_report() const;
  /// @brief The integrator's caches: their rays, seconds and bytes.
  const render::RenderStats& setup_stats() const;
  /// @brief The pixels of `window` (an InputError outside the image); stats gain its counters.
  render::Film render(const render::PixelWindow& window, render::RenderStats& stats, const Progress& progress = {}) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m;
};

/// @brief The render scene of a baked world: camera, sky, lights, materials, NanoVDB
/// volumes and Embree objects (meshes read from disk, terrain meshes from the terrains).
render::RenderScene make_render_scene(const Scene& scene, const World& world);

}  // namespace wg::scene
