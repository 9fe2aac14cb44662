// The pressure projection of the weather model's dynamics (SPEC.md §7a): the face velocities
// made discretely divergence-free in the anelastic sense, Σ_faces ±ρ₀_f u_f = 0 in every
// fluid cell, by subtracting the gradient of a pressure potential ψ that solves
//   Σ_f ρ₀_f (ψ_c − ψ_nb) = −Σ_f ±ρ₀_f u*_f        (per fluid cell c),
// u_f ← u*_f − (ψ_+ − ψ_−). Walls (bottom, top) and faces touching a solid cell carry no flow;
// open lateral faces carry the flow they are given (∂ψ/∂n = 0: the inflow the model
// prescribes, the outflow it extrapolates from inside), first balanced so that as much air
// leaves as enters; periodic ones wrap. (Holding ψ = 0 outside instead lets a column of warm
// air at an open side rise without limit, a chimney with no hydrostatic pressure around it.)
// Solved by HYPRE's conjugate gradients preconditioned by its structured-grid multigrid
// (PFMG; diagonal scaling where that does not converge), to a relative residual of 1e-10 or
// a root-mean-square divergence below a given bound, whichever comes first, warm-started
// from the last two solves' ψ extrapolated in time (2ψⁿ − ψⁿ⁻¹: a quarter fewer iterations
// than ψⁿ alone); one MPI rank and one thread, so that the wind does not depend on the
// thread count (docs/decisions.md 46).
#pragma once

#include <memory>
#include <vector>

#include <worldgen/sim/grid.h>

namespace wg::sim {

struct ProjectionStats {
  int iterations = 0;
  double residual = 0;        ///< the solver's relative residual
  double max_divergence = 0;  ///< after: max over fluid cells of |Σ_f ±ρ₀_f u_f| / ρ₀ (m/s)
  bool converged = true;      ///< false: the solver stopped at its iteration limit above the tolerance
};

class PressureProjection {
 public:
  /// @brief Builds the Poisson system for the grid, its solids, boundaries and base state.
  /// The solve stops at a relative residual of `tolerance`, or where the residual's root
  /// mean square over the fluid cells, |Σ_f ±ρ₀_f u_f| at the mean ρ₀, is below
  /// `divergence_tolerance` m/s (0: no such bound).
  PressureProjection(const GridShape& shape, const SolidMask& solid, Lateral lateral, const BaseState& base, double tolerance = 1e-10,
                     double divergence_tolerance = 0.0);
  ~PressureProjection();
  /// @brief Projects u in place. Returns the solver's figures.
  ProjectionStats project(FaceVelocity& u);
  /// @brief Max over fluid cells of |Σ_f ±ρ₀_f u_f| / ρ₀_cell (m/s): 0 for a divergence-free field.
  double max_divergence(const FaceVelocity& u) const;
  /// @brief Sets to 0 the velocities of walls and faces touching a solid cell.
  void apply_walls(FaceVelocity& u) const;
  /// @brief Open sides: scales the outflow through the open faces (or, where too little
  /// flows out for that, shifts every open face, inflow included) so that the net mass flux
  /// through them is zero, which the
  /// Neumann problem needs. project() calls it first.
  void balance_open_faces(FaceVelocity& u) const;
  /// @brief The last solve's ψ, one value per fluid cell, and the one before it (empty
  /// before the second solve): the next solve's warm start. A resumed run restores both so
  /// that it continues bit for bit.
  const std::vector<double>& potential() const;
  const std::vector<double>& previous_potential() const;
  void set_potential(const std::vector<double>& psi, const std::vector<double>& previous = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> m;
};

}  // namespace wg::sim
