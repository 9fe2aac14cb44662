// Rain for display (SPEC.md §7a): particles drawn from the rain water q_r of every cell with a
// fixed per-cell seed, so a frame's drops depend on its state and the seed only. They carry no
// mass of their own. Per cell, the expected count is the cell's rain mass × `per_kg`; sizes
// follow Marshall–Palmer, N(D) ∝ e^{−λD} with λ = 4.1 R^{−0.21} mm⁻¹ for the cell's rain rate
// R = ρ q_r v_t (mm/h); each drop falls at v(D) = 9.65 − 10.3 e^{−0.6 D} m/s in the wind.
#pragma once

#include <cstdint>
#include <vector>

#include <worldgen/sim/grid.h>
#include <worldgen/sim/microphysics.h>

namespace wg::sim {

struct RainDrop {
  Vec3d position;     ///< world, m
  Vec3d velocity;     ///< m/s: the wind at the drop plus its fall speed
  double diameter_mm;
};

/// @brief The drops of one frame. `per_kg`: display drops per kg of rain water (> 0).
/// `wind` may be null (drops fall straight down).
std::vector<RainDrop> rain_particles(const MoistState& s, const SolidMask& solid, const BaseState& base, const FaceVelocity* wind,
                                     Lateral lateral, uint64_t seed, double per_kg);

}  // namespace wg::sim
