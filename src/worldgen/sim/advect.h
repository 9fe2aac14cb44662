// Flux-form (finite-volume) transport of the weather model's cell-centred scalars — q_v, q_c,
// q_r and the air masses' tracers (SPEC.md §7a: "only flux-form (finite-volume) transport and
// paired ± microphysics transfers give that"). The conserved quantity is ρ₀(y)·q per cell; a
// face carries the mass flux F = ρ₀_face · u_face · dx² · dt times a face value of q, which is
// subtracted from one cell and added to the other, so Σ ρ₀ q V changes only by what crosses the
// open lateral sides (returned to the caller, for the water budget), whatever the velocity.
//
// Scheme: unsplit MUSCL — each face takes a limited upwind-biased reconstruction of its upwind
// cell along the face normal (Koren's limiter on the third-order κ = 1/3 value by default) —
// stepped by SSP-RK2 (Heun; Shu & Osher 1988) or, for a longer step, by SSP-RK(s, 2) with s
// stages (Spiteri & Ruuth 2002; `advect_ssp`, what the weather model uses), every stage from the
// previous stage's whole state, no dimensional splitting. Second order in time, second to third in space where
// smooth (first at extrema, where the limiter clips), positive-definite and, in a flow with
// discrete ∇·(ρ₀u) = 0, bounded by the field's old extremes (a uniform field stays uniform to
// round-off) while every cell's Courant number (below) is within kAdvectCourantLimit.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include <worldgen/sim/grid.h>

namespace wg::sim {

/// @brief Limiter of the upwind cell's reconstruction at a face: with a = q − q_behind and
/// b = q_ahead − q along the flow, the face value is q + σ/2. All are TVD: σ = 0 at an
/// extremum and |σ/2| ≤ min(|a|, |b|), so the face value lies between q and q_ahead and never
/// exceeds 2q − q_behind, which is what the positivity bound below needs.
enum class Limiter {
  Koren,               ///< Koren 1993: minmod(2a, (a + 2b)/3, 2b), third-order upwind-biased where smooth
  MonotonizedCentral,  ///< van Leer 1977's MC: minmod(2a, (a + b)/2, 2b), second order
  VanLeer,             ///< van Leer 1974: 2ab / (a + b), second order, smooth
  Minmod,              ///< minmod(a, b), the most diffusive
};

/// @brief An open lateral side of the box.
enum class Side { XMin, XMax, ZMin, ZMax };

/// @brief The value of q carried in through the inflow faces of an open side, by face row j
/// (height) in [0, ny): the same along the whole side. An empty function means 0. Called
/// once per open side and row per `advect` call (not per face); outflow faces never use it.
using InflowValue = std::function<double(Side side, int j)>;

/// @brief What the transport needs of the grid besides the velocity.
struct AdvectDomain {
  const BaseState* base = nullptr;   ///< ρ₀ per row (required): rho_cell [ny], rho_face [ny + 1], kg/m³, > 0
  const SolidMask* solid = nullptr;  ///< solid cells, never read or written and closed to flux; null = none
  Lateral x = Lateral::Periodic;     ///< the x sides (i = 0 and i = nx)
  Lateral z = Lateral::Periodic;     ///< the z sides (k = 0 and k = nz)
  Limiter limiter = Limiter::Koren;
  /// Faces whose two cells are 0 (and, on an open side, whose inflow value is 0) are given the
  /// flux 0 without computing it, a row of faces at a time: the same values (such a face's
  /// flux is 0 with every limiter), much faster for cloud water and rain, which are 0 in most
  /// of the box. Off only to check that.
  bool skip_zero_rows = true;
};

/// @brief One transported field and its inflow values on open sides.
struct AdvectField {
  ScalarField* q = nullptr;  ///< advected in place (kg/kg, or any per-dry-air-mass quantity)
  InflowValue inflow;        ///< used only where a side is Open
};

/// @brief The largest Courant number (max_courant, below) for which `advect` keeps a
/// non-negative field non-negative (and, with ∇·(ρ₀u) = 0, within its old bounds). The proof:
/// each forward-Euler stage gives q_new ≥ q·(1 − 2·C) with every limiter, since an outflow face
/// value is at most twice the upwind cell's q; SSP-RK2 is a convex combination of such stages.
inline constexpr double kAdvectCourantLimit = 0.5;

/// @brief What the mass fluxes need of a domain besides the velocity — which faces are open to
/// flux (not touching a solid cell or a wall) and which of each face's outer cells are there —
/// made once (in parallel, 2 bytes per face) and shared by the steps in that domain
/// (`max_courant` and `AdvectStep` below), which then only multiply velocities. Keeps a copy
/// of the domain's densities and its solid mask by pointer: the mask must outlive the geometry
/// and every step made over it, and must not change (its faces' flags would go stale). Copies
/// share one geometry.
class AdvectGeometry {
 public:
  AdvectGeometry(const GridShape& shape, const AdvectDomain& domain);
  const GridShape& shape() const;
  struct Impl;

 private:
  friend class AdvectStep;
  friend double max_courant(const FaceVelocity& vel, const AdvectGeometry& geometry, double dt);
  std::shared_ptr<const Impl> m;
};

/// @brief The largest over fluid cells of C = Σ_outflow faces |F| / (ρ₀_cell dx³), with
/// F = ρ₀_face u dx² dt on the faces open to flux (faces touching a solid cell, the walls at
/// y = 0 and y = ny·dx, and the x face i = nx / the z face k = nz when Periodic are ignored, as
/// in `advect`). Keep it ≤ kAdvectCourantLimit (the bound is nearly sharp: a box of ones in a
/// uniform diagonal wind first undershoots at C ≈ 0.7, in a wind along x at C ≈ 0.9).
/// O(cells), parallel.
double max_courant(const FaceVelocity& vel, const AdvectDomain& domain, double dt);
/// @brief The same over a geometry made once for the domain: the same value, without the
/// geometry's set-up; the face fluxes are made row by row, never stored.
double max_courant(const FaceVelocity& vel, const AdvectGeometry& geometry, double dt);

/// @brief The number of equal sub-steps of dt that keep max_courant ≤ kAdvectCourantLimit (≥ 1).
int advect_substeps(const FaceVelocity& vel, const AdvectDomain& domain, double dt);

/// @brief The stages s of the SSP-RK(s, 2) step (`advect_ssp`) that keep a step of Courant
/// number `courant` (max_courant over the whole step) within the positivity bound: each of
/// its forward-Euler stages has Courant courant / (s − 1) ≤ kAdvectCourantLimit; at least 2.
inline int ssp_stages(double courant) {
  return std::max(2, int(std::ceil(courant / kAdvectCourantLimit)) + 1);
}

/// @brief ssp_stages of the step dt in `vel`.
int advect_stages(const FaceVelocity& vel, const AdvectDomain& domain, double dt);

/// @brief Advances q by dt in the face velocities `vel` (m/s; the staggered layout of
/// FaceVelocity), in place. Faces touching a solid cell and the top and bottom walls carry
/// nothing whatever `vel` holds there; with Periodic x the face i = nx is the face i = 0 (its
/// own stored value is ignored), likewise z. An Open side's inflow faces (velocity into the box)
/// carry `inflow(side, j)`, its outflow faces the adjacent cell's q.
/// @return the mass of q that entered the box through open sides during dt, kg (negative when
/// more left): Σ ρ₀ q dx³ after = before + return value, to round-off. 0 when all is periodic.
/// Cost: two stages of three faces per cell, about 9.3 ms per step for one field of 64³ cells
/// on one core (28 M cells/s, `wg_bench_sim`, the AVX2 face loop), and about 45 bytes per cell
/// of temporaries (the face fluxes are made row by row, not stored); parallel over k-slabs,
/// the same bytes whatever the thread count.
/// Positivity needs max_courant ≤ kAdvectCourantLimit and inflow values ≥ 0.
double advect(ScalarField& q, const FaceVelocity& vel, const AdvectDomain& domain, double dt,
              const InflowValue& inflow = {});

/// @brief `advect` of several fields in one velocity (they share the mass fluxes); field f's
/// boundary mass is element f of the result. Each field ends exactly as if advected alone.
std::vector<double> advect(std::span<const AdvectField> fields, const FaceVelocity& vel,
                           const AdvectDomain& domain, double dt);

/// @brief `substeps` equal steps of dt / substeps of the fields in one velocity, the mass
/// fluxes made once for all of them; element [s][f] is field f's boundary mass in sub-step s.
/// The same bytes as as many calls of `advect` above.
std::vector<std::vector<double>> advect_substepped(std::span<const AdvectField> fields, const FaceVelocity& vel,
                                                   const AdvectDomain& domain, double dt, int substeps);

/// @brief One step dt of the fields by SSP-RK(s, 2), s = `stages` ≥ 2 (Spiteri & Ruuth 2002):
/// s − 1 forward-Euler stages of dt / (s − 1), the last combined with the start as
/// u₀/s + (s − 1)/s · (u_{s−1} + L(u_{s−1})). Second order in time; positive (and bounded)
/// for max_courant(dt) ≤ (s − 1)·kAdvectCourantLimit, so a step of Courant C costs
/// ssp_stages(C) ≈ 2C + 1 stages where Heun sub-stepped to the same bound costs 2·⌈2C⌉.
/// stages = 2 is `advect` (the same bytes). Element f is field f's boundary mass.
std::vector<double> advect_ssp(std::span<const AdvectField> fields, const FaceVelocity& vel, const AdvectDomain& domain, double dt,
                               int stages);

/// @brief One SSP-RK(s, 2) step of dt in `vel` (what `advect_ssp` does), its mass fluxes made
/// once, in parallel, by the constructor; then `run` advances one field at a time. Calls for
/// different fields may run on different threads at once, each with its own `slot` in
/// [0, slots) (the stage buffers, about 24 bytes a cell, allocated at a slot's first use): so
/// the fields can be shared out between threads as they come free, each field's bytes the
/// same whichever thread moves it. `run` returns the field's boundary mass.
/// A step kept from one call to the next (the second constructor, then `set` each step) keeps
/// its flux arrays and stage buffers, so a model's steps allocate no whole-grid arrays; `set`
/// must not run beside `run`.
class AdvectStep {
 public:
  AdvectStep(const FaceVelocity& vel, const AdvectDomain& domain, double dt, int stages, int slots = 1);
  /// @brief A step over `geometry` with no velocity yet: `set` it before `run`.
  explicit AdvectStep(const AdvectGeometry& geometry, int slots = 1);
  /// @brief Makes the mass fluxes of the step dt of `stages` stages in `vel` (on the geometry's
  /// grid), the same bytes as the first constructor's.
  void set(const FaceVelocity& vel, double dt, int stages);
  ~AdvectStep();
  AdvectStep(const AdvectStep&) = delete;
  AdvectStep& operator=(const AdvectStep&) = delete;
  double run(const AdvectField& field, int slot = 0) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m;
};

/// @brief Σ ρ₀_cell(j) · q · dx³ over the fluid cells, summed in index order (k, j, i), kg.
double total_mass(const ScalarField& q, const AdvectDomain& domain);

}  // namespace wg::sim
