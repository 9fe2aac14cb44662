// The weather model (SPEC.md §7a): anelastic dynamics and warm-rain microphysics on one
// staggered grid, stepped deterministically. One step from the state (uⁿ, scalarsⁿ):
//   the wind: 1. advected by itself (semi-Lagrangian), 2. buoyancy from scalarsⁿ on the
//   vertical faces, on the air uⁿ's vertical motion brings over the step, saturated air
//   condensing as it rises (so that the wind–θ coupling is forward–backward for gravity
//   waves, dry or moist), 3. the pressure projection (∇·(ρ₀u) = 0, walls and solids closed) → uⁿ⁺¹;
//   the scalars: 4. θ, q_v, q_c, q_r and the masses' tracers moved in flux form by uⁿ (the
//   last projection's wind, divergence-free; SSP-RK(s, 2) with s for the Courant limit), 5. the moist
//   physics (rain production, evaporation, adjustment, sedimentation) → scalarsⁿ⁺¹.
// 1–3 and 4 read only the step's starting state, so the scalars move beside the pressure
// solve (HYPRE is one thread) where two threads are allowed, field by field, the solve's thread
// taking the fields left when it is done (docs/decisions.md 59, 66); the result is the same
// either way. start() projects the initial wind.
// Water is kept in a budget: what is aloft, what was collected on the ground and what crossed
// open sides sum to the initial water to round-off.
#pragma once

#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <worldgen/sim/advect.h>
#include <worldgen/sim/grid.h>
#include <worldgen/sim/microphysics.h>
#include <worldgen/sim/projection.h>
#include <worldgen/sim/thermo.h>

namespace wg::sim {

struct ModelSetup {
  GridShape shape;
  Lateral lateral = Lateral::Periodic;
  SolidMask solid;                                       ///< empty = no solids
  std::function<double(double)> theta_bar = [](double) { return 300.0; };  ///< base θ (K) at height y above the bottom
  double surface_pressure = 100000.0;                    ///< Pa
  Constants constants;
  int tracers = 0;                                       ///< air-mass tracers
  bool rain = true;                                      ///< false: cloud only, no rain (reversible)
  /// the pressure solve stops where the root-mean-square divergence left in a cell,
  /// |Σ_f ±ρ₀_f u_f| / ρ₀, is below this (m/s), or at a relative residual of 1e-10; 0: the latter only
  double pressure_tolerance = 3e-5;
  /// the longest sub-step (s) of each cell's rain production, evaporation and saturation
  /// adjustment within a step (docs/decisions.md 68); 0: one step of Δt
  double physics_time_step = 2.5;
};

struct StepStats {
  int projection_iterations = 0;
  bool projection_converged = true;
  double max_divergence = 0;
  int advect_stages = 0;  ///< the scalars' SSP-RK(s, 2) stages this step (ssp_stages of its Courant number)
  int sediment_substeps = 0;
  double max_wind = 0;
  double courant = 0;  ///< the scalars' Courant number over the whole step (max_courant)
  MicrophysicsStats micro;
  /// wall time per phase; the transport's summed over the threads that moved fields (beside
  /// the projection, and on its thread after it), less the physics, which one of them ran
  /// once the water had moved
  double seconds_wind = 0, seconds_projection = 0, seconds_transport = 0, seconds_physics = 0;
};

class Model {
 public:
  explicit Model(const ModelSetup& setup);
  ~Model();

  /// @brief After setting the initial state: fixes θ̄_v per row (the initial horizontal mean
  /// over fluid cells, the reference of buoyancy), the open sides' inflow profiles (the
  /// initial state's side columns) and the water budget's start.
  void start();
  StepStats step(double dt);

  const GridShape& shape() const { return m_shape; }
  const BaseState& base() const { return m_base; }
  const SolidMask& solid() const { return m_solid; }
  Lateral lateral() const { return m_lateral; }

  FaceVelocity wind;
  MoistState moist;
  std::vector<ScalarField> tracers;
  std::vector<double> precipitation;  ///< kg collected per ground column (i + k·nx)

  /// @brief Σ ρ₀ (q_v + q_c + q_r) V aloft, kg.
  double water_aloft() const;
  /// @brief Net kg of water that entered through open sides so far.
  double water_in() const { return m_water_in.value(); }
  double water_start() const { return m_water_start; }
  /// @brief |aloft + collected − in − start| / start.
  double water_drift() const;
  /// @brief Σ (c_p T + L_v q_v + g y) ρ₀ V over fluid cells (J): the moist static energy aloft,
  /// conserved by the moist physics up to what rain carries down (for the frame logs).
  double static_energy() const;

  /// @brief The evolving state (wind, θ, water, tracers, precipitation, water budget, the
  /// pressure solver's warm start) as bytes; restore() on a Model made from the same setup
  /// and started continues bit for bit.
  std::string save() const;
  /// @brief save()'s bytes appended to `out`, which is grown once to fit them.
  void save_to(std::string& out) const;
  /// @brief save()'s bytes written to `out` (a file: no copy of them in memory).
  void save_to(std::ostream& out) const;
  /// @brief Throws std::invalid_argument when the bytes do not fit this model's grid.
  void restore(const std::string& bytes);

 private:
  GridShape m_shape;
  Lateral m_lateral;
  SolidMask m_solid;
  BaseState m_base;
  template <typename Put>
  void write_state_bytes(Put&& put) const;
  Constants m_k;
  FaceVelocity m_wind_before;  // during a step, the wind it started with (no state between steps)
  bool m_rain = true;
  double m_physics_step = 2.5;
  std::vector<double> m_theta_row, m_theta_v_bar;
  std::unique_ptr<PressureProjection> m_projection;
  AdvectDomain m_domain;
  std::optional<AdvectGeometry> m_geometry;  // the transport's faces, made with the domain
  std::unique_ptr<AdvectStep> m_transport;   // the scalars' step, its buffers kept between steps
  // inflow profiles per field (θ, q_v, q_c, q_r, tracers…), per side and row
  std::vector<std::vector<double>> m_inflow;  // [field][side·ny + j]
  FaceVelocity m_wind0;                       // the initial wind: open sides' inflow
  CompensatedSum m_water_in;
  double m_water_start = 0;
};

}  // namespace wg::sim
