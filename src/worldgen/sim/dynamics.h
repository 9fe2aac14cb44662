// The weather model's dry dynamics pieces (SPEC.md §7a): the hydrostatic anelastic base
// state of a potential-temperature profile, semi-Lagrangian advection of the staggered wind
// (second-order midpoint back-trace, trilinear sampling of each face lattice), and the
// buoyancy B = g (θ_v − θ̄_v) / θ̄_v − g (q_c + q_r) added on the vertical faces.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include <worldgen/sim/grid.h>
#include <worldgen/sim/microphysics.h>
#include <worldgen/sim/thermo.h>

namespace wg::sim {

/// @brief The base state of a θ profile θ̄(y) (K, y above the grid's bottom) and a surface
/// pressure (Pa): hydrostatic Exner dπ/dy = −g / (c_p θ̄) integrated from the bottom (cell
/// centres and faces), p = p₀ π^{1/κ}, ρ₀ = p / (R_d θ̄ π). Also returns θ̄ per cell row.
BaseState hydrostatic_base(const GridShape& s, const std::function<double(double)>& theta_bar, double surface_pressure,
                           const Constants& k, std::vector<double>& theta_row);

/// @brief The wind at world point p from the face lattices (trilinear per component; walls
/// and open boundaries clamp, periodic axes wrap).
Vec3d sample_velocity(const FaceVelocity& u, Lateral lateral, const Vec3d& p);

/// @brief The same for many points: the face lattices are set up once.
class VelocitySampler {
 public:
  VelocitySampler(const FaceVelocity& u, Lateral lateral);
  ~VelocitySampler();
  Vec3d operator()(const Vec3d& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m;
};

/// @brief u ← u advected by itself over dt (semi-Lagrangian, midpoint back-trace), in place.
/// With open sides the rows of faces go through SIMD lanes unless `simd` is false: the same
/// bytes either way (the flag is for the test that says so).
void advect_velocity(FaceVelocity& u, Lateral lateral, double dt, bool simd = true);
/// @brief The same from `from` into `to` (reshaped to it where it differs), every face
/// written: `from` keeps the old wind without a copy of it. `to` must not be `from`.
void advect_velocity(const FaceVelocity& from, FaceVelocity& to, Lateral lateral, double dt, bool simd = true);

/// @brief v ← v + dt·B on the interior vertical faces, B from the cells on either side:
/// θ_v = θ (1 + 0.61 q_v), θ̄_v the base row's value, condensate loading q_c + q_r. With
/// `displacing` (the wind that moves the scalars over the step), B acts on the air the step's
/// vertical motion brings, X − dt·v·∂X/∂y: the coupling of wind and θ is then
/// forward–backward for gravity waves (neutral for N·dt < 2) instead of forward–forward
/// (amplified by √(1 + N²dt²) a step). With `base` too, the air brings its total water and
/// θ_l = θ − (L_v / c_p π) q_c and is saturation-adjusted at the cell's pressure, so that a
/// saturated parcel condenses as it rises (the moist stability); without, only θ moves, as
/// in dry air.
void add_buoyancy(FaceVelocity& u, const MoistState& s, const SolidMask& solid, const std::vector<double>& theta_v_bar, double dt,
                  const Constants& k, const FaceVelocity* displacing = nullptr, const BaseState* base = nullptr);

}  // namespace wg::sim
