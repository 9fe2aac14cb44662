// Integrators over one scene interface (DESIGN.md): `raycast`, the paper's hybrid Whitted
// ray tracer with single scattering (fast, deterministic), and `volpath`, unbiased
// volumetric path tracing (SPEC.md §6a). Both fill the same film through one progressive
// driver: passes of samples over tiles, per-(pixel, sample) random streams, so the image
// depends on the seed and the samples taken, never on threads, tiles or pass sizes.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <worldgen/core/progress.h>
#include <worldgen/render/color.h>
#include <worldgen/render/film.h>
#include <worldgen/render/render_scene.h>
#include <worldgen/render/sampler.h>

namespace wg::render {

/// @brief How a voxel's density is read between voxel centres (SPEC §6a): the same choice
/// for both integrators and for a reference renderer.
using VolumeFilter = volume::Filter;

struct RenderSettings {
  std::string integrator = "raycast";  ///< "raycast" | "volpath"
  int spp = 4;                         ///< samples per pixel (the most, when time_limit is set)
  double time_limit = 0;               ///< seconds of sampling, 0 = none
  int max_depth = 8;  ///< Mitsuba's counting: 1 = emitters and sky seen directly, 2 = direct light, −1 = unlimited
  uint64_t seed = 0;
  /// only these pixels (empty: all): each is the same as in the whole image, bit for bit, so
  /// windows rendered apart (processes, machines) assemble into the whole render
  PixelWindow window;
  bool aov_depth = false, aov_transmittance = false;
  VolumeFilter filter = VolumeFilter::Nearest;
  uint64_t memory_budget = 0;  ///< bytes in all, 0 = unlimited
  uint64_t memory_used = 0;    ///< bytes of it already taken (baked grids, NanoVDB copies)
  std::string budget_label;    ///< names the budget in messages ("scene.toml: world.memory_budget_mib (4096 MiB)")
  // raycast
  int light_cache_cell = 0;   ///< edge of the sun's transmittance cache cells in voxels (0 = automatic)
  int sky_directions = 96;    ///< directions of the in-scattered sky quadrature (media), [0, 256]
  int sky_samples = 4;        ///< cosine-weighted sky directions per surface shading point and sample
  // volpath
  int rr_depth = 5;           ///< Russian roulette from this path length on
  // progressive output: `checkpoint(film)` after a pass when this many seconds have passed
  // since the last one (0 = never); the film holds the samples of every completed pass
  double checkpoint_seconds = 0;
  std::function<void(const Film&)> checkpoint;
  Progress progress;
};

/// @brief One integrator, prepared for a scene (caches, majorants built).
class Integrator {
 public:
  virtual ~Integrator() = default;
  /// @brief Computes camera samples; one per thread, never shared.
  class Worker {
   public:
    virtual ~Worker() = default;
    /// @brief Radiance along a camera ray.
    virtual Rgb sample(const Ray& ray, Sampler& sampler) = 0;
    /// @brief Adds this worker's counters to `stats` (called once, under a lock).
    virtual void add_stats(RenderStats& stats) const = 0;
  };
  virtual std::unique_ptr<Worker> make_worker() const = 0;
};

/// @brief Prepares the integrator `settings.integrator` names for `scene`, keeping a copy of
/// the settings (the scene must outlive it; its caches are
/// counted against `settings.memory_budget` before they are allocated: BudgetError).
std::unique_ptr<Integrator> make_integrator(const RenderScene& scene, const RenderSettings& settings, RenderStats& stats);

/// @brief Renders progressively until `settings.spp` samples per pixel or `time_limit`
/// seconds, whichever comes first. Cancelled (progress hook) after a completed pass, it
/// returns the film so far with stats.interrupted set; before one, it throws wg::Cancelled.
Film render(const RenderScene& scene, const RenderSettings& settings, RenderStats& stats);

/// @brief The same with an integrator already prepared for `scene` and these settings (its
/// caches built once for many windows; make_integrator's memory is not counted again).
Film render(const RenderScene& scene, const Integrator& integrator, const RenderSettings& settings, RenderStats& stats);

/// @brief Bytes the film of a w × h render needs (image, accumulators and AOVs).
uint64_t film_bytes(int width, int height, bool depth, bool transmittance);

// The integrators themselves (raycast.cpp, volpath.cpp).
std::unique_ptr<Integrator> make_raycast(const RenderScene& scene, const RenderSettings& settings, RenderStats& stats);
std::unique_ptr<Integrator> make_volpath(const RenderScene& scene, const RenderSettings& settings, RenderStats& stats);

}  // namespace wg::render
