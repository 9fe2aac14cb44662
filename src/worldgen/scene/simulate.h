// `worldgen simulate`: the weather model (SPEC.md §7a, sim/) run over a scene. The scene's
// `[simulation]` table sets the domain, grid and clock; its `air_mass` volumes the initial
// air (each with a tracer); its solid voxels (terrain) become obstacles. Every frame writes
//   DIR/frame_NNNN.vdb   grids density (renderable cloud), q_v, q_c, q_r, temperature,
//                        velocity (cell-centred vec3) and tracer_<mass>,
//   DIR/rain_NNNN.ply    display rain drops (points with velocity and diameter),
//   DIR/frame_NNNN.json  the frame's budget: water, energy, wind, Courant number, solver,
//   DIR/precipitation.{exr,png} (and .tif, georeferenced, where the terrain is a DEM): the
//                        rain collected so far, mm,
//   DIR/simulation.state the model's state after the frame (atomic; a later run resumes from it),
// and with `render` DIR/frame_NNNN.png through the scene's camera.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include <worldgen/core/progress.h>
#include <worldgen/scene/render_job.h>
#include <worldgen/scene/scene.h>

namespace wg::scene {

struct SimulateOptions {
  std::filesystem::path out_dir;
  std::optional<int> frames;          ///< overrides duration: this many frames after the initial one
  std::optional<double> duration;     ///< overrides simulation.duration, s
  bool render = false;                ///< render frames to DIR/frame_NNNN.png
  int render_every = 1;               ///< with render: frames 0, n, 2n … only
  std::optional<int> width, height, spp;  ///< render overrides
  bool restart = false;               ///< ignore a saved state and start from the scene
  Progress progress;
  std::function<void(const std::string&)> log;
};

struct SimulateReport {
  std::string scene, out_dir;
  int nx = 0, ny = 0, nz = 0;
  double cell_size = 0;
  int first_frame = 0, last_frame = 0;  ///< frames computed by this run (first_frame − 1 resumed)
  bool resumed = false;
  int steps = 0;
  double simulated_seconds = 0;         ///< by this run
  double seconds = 0, setup_seconds = 0, step_seconds = 0, output_seconds = 0, render_seconds = 0;
  double seconds_wind = 0, seconds_projection = 0, seconds_transport = 0, seconds_physics = 0;
  double water_drift = 0;               ///< the largest over the run's steps' frames
  int solid_cells = 0;
  std::string to_json() const;
  double cell_updates_per_second() const {
    return step_seconds > 0 ? double(nx) * ny * nz * steps / step_seconds : 0.0;
  }
};

/// @brief Runs (or resumes) the simulation. Throws KeyError/InputError for bad scenes or a
/// state file of another scene, BudgetError above world.memory_budget_mib, Cancelled when the
/// progress hook asks (the frames written so far stay, and a rerun resumes after them).
SimulateReport simulate(const Scene& scene, const SimulateOptions& options);

/// @brief Renders frame `frame` of the simulation `worldgen simulate` wrote into `dir` from its
/// files (frame_NNNN.vdb, rain_NNNN.ply) to options.image (default DIR/frame_NNNN.png): the
/// bytes `simulate --render` writes for it, so frames can be rendered apart (worldgen.dask) —
/// for y-up exports (a z-up frame is rendered from the model's y-up copy while simulating).
RenderReport render_simulation_frame(const Scene& scene, const std::filesystem::path& dir, int frame, RenderOptions options);

}  // namespace wg::scene
