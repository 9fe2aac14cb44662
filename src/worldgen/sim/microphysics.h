// Warm-rain microphysics of the weather model, one time step per cell (SPEC.md §7a, the
// DCMIP-2016 Kessler routine's order): Kessler autoconversion and accretion (implicit in q_r,
// as DCMIP), rain evaporation in subsaturated air (capped by the rain there is and by what
// saturates the air), saturation adjustment iterated to convergence (latent heat into θ),
// then sedimentation of rain at its terminal velocity, sub-cycled so that v_t·Δt ≤ 0.8·Δy,
// in flux form: what leaves a cell enters the one below, and what meets the ground or a
// solid cell is added to that column's precipitation. Every transfer is paired (what one
// species loses another gains), so Σ ρ₀ (q_v + q_c + q_r) V + precipitation is conserved to
// round-off, and T + (L_v/c_p) q_v is conserved by the phase changes. The processes before
// sedimentation may take several sub-steps in each cell (docs/decisions.md 68): at a 10 s step
// one linearised step of each under-states the rain that reaches the ground by 6 %.
#pragma once

#include <vector>

#include <worldgen/sim/grid.h>
#include <worldgen/sim/thermo.h>

namespace wg::sim {

struct MoistState {
  ScalarField theta, qv, qc, qr;  ///< potential temperature (K) and mixing ratios (kg/kg)
  explicit MoistState(const GridShape& s = {}) : theta(s), qv(s), qc(s), qr(s) {}
};

struct MicrophysicsStats {
  double condensed = 0;     ///< kg of vapour turned to cloud (net, may be negative)
  double rain_formed = 0;   ///< kg of cloud turned to rain
  double evaporated = 0;    ///< kg of rain evaporated
  double precipitated = 0;  ///< kg of rain that reached the ground this step
  int sediment_substeps = 0;
  int phase_substeps = 0;   ///< sub-steps of the cell-local processes
};

/// @brief One step of the moist physics. `precipitation` holds, per ground column
/// (i + k·nx), the kg of rain collected so far; it is added to.
/// `rain` false: condensation and evaporation of cloud only (no rain forms: the reversible
/// moist thermodynamics of Bryan & Fritsch's benchmark). `phase_step` > 0: each cell's
/// processes before sedimentation (rain production, evaporation, adjustment) take
/// ⌈dt / phase_step⌉ equal sub-steps (docs/decisions.md 68); 0: one step of dt.
MicrophysicsStats microphysics_step(MoistState& s, const SolidMask& solid, const BaseState& base, double dt,
                                    std::vector<double>& precipitation, const Constants& k = {}, bool rain = true,
                                    double phase_step = 0.0);

/// @brief The same step in pieces that threads can share, layer by layer (k, a slice of
/// constant z: its cells' processes and its columns' rain are its own): every layer's
/// phase_changes, in any order and on any thread; then begin_sedimentation once; then every
/// layer's sediment; then finish. The result is microphysics_step's, bit for bit.
class MicrophysicsStep {
 public:
  MicrophysicsStep(MoistState& s, const SolidMask& solid, const BaseState& base, double dt, std::vector<double>& precipitation,
                   const Constants& k = {}, bool rain = true, double phase_step = 0.0);
  int layers_count() const { return int(layers.size()); }
  void phase_changes(int k);  ///< layer k's cells, then its fastest rain
  void begin_sedimentation(); ///< after every layer's phase changes: the sub-steps from the fastest rain
  void sediment(int k);       ///< layer k's columns
  MicrophysicsStats finish() const;  ///< the sums, in layer order

 private:
  struct Layer {
    double condensed = 0, rain_formed = 0, evaporated = 0, precipitated = 0, vmax = 0;
  };
  MoistState& s;
  const SolidMask& solid;
  const BaseState& base;
  std::vector<double>& precipitation;
  Constants kc;
  double dt;
  bool rain;
  int n_phase = 1, n = 1;
  double vmax = 0.0;
  std::vector<Layer> layers;  // per layer, summed in layer order: the figures do not depend on the threads
};

/// @brief Σ ρ₀ (q_v + q_c + q_r) V over the fluid cells, kg, summed in a fixed order.
double total_water(const MoistState& s, const SolidMask& solid, const BaseState& base);

}  // namespace wg::sim
