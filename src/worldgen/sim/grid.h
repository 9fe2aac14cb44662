// The weather model's grids (SPEC.md §7a): a box of nx × ny × nz cubic cells of edge dx
// (y up), cell-centred scalars and face-normal velocities on the staggered (MAC) grid — u on
// the x-faces, v on the y-faces, w on the z-faces — a solid mask for terrain and obstacles,
// and the anelastic base-state density ρ₀(y) per cell row and face row. All in double: water
// is conserved to round-off, and sums are taken in a fixed order (same result whatever the
// thread count).
#pragma once

#include <cstddef>
#include <cmath>
#include <cstdint>
#include <vector>

#include <worldgen/core/math.h>

namespace wg::sim {

/// @brief Neumaier's compensated sum: the water budget's totals over a million cells stay
/// exact to a few ulps (a plain sum loses ~1e-12 relative there).
struct CompensatedSum {
  double sum = 0.0, c = 0.0;
  void add(double x) {
    const double t = sum + x;
    c += std::fabs(sum) >= std::fabs(x) ? (sum - t) + x : (x - t) + sum;
    sum = t;
  }
  double value() const { return sum + c; }
};

struct GridShape {
  int nx = 0, ny = 0, nz = 0;
  double dx = 1.0;   ///< cell edge, m
  Vec3d origin;      ///< world position of the min corner of cell (0, 0, 0)
  size_t cells() const { return size_t(nx) * size_t(ny) * size_t(nz); }
  size_t index(int i, int j, int k) const { return (size_t(k) * size_t(ny) + size_t(j)) * size_t(nx) + size_t(i); }
  double cell_volume() const { return dx * dx * dx; }
  /// @brief World position of the centre of cell (i, j, k).
  Vec3d centre(int i, int j, int k) const { return origin + Vec3d(i + 0.5, j + 0.5, k + 0.5) * dx; }
};

/// @brief Lateral (x and z) boundaries; the bottom (y = 0) and the top are always rigid walls.
enum class Lateral { Periodic, Open };

struct ScalarField {
  GridShape shape;
  std::vector<double> v;  ///< per cell, GridShape::index order
  explicit ScalarField(const GridShape& s = {}, double value = 0.0) : shape(s), v(s.cells(), value) {}
  double& at(int i, int j, int k) { return v[shape.index(i, j, k)]; }
  double at(int i, int j, int k) const { return v[shape.index(i, j, k)]; }
};

/// @brief Face-normal velocities: u[(k·ny + j)·(nx+1) + i] on the x-face between cells i−1 and
/// i; v[(k·(ny+1) + j)·nx + i] on the y-face below cell j; w[(k·ny + j)·nx + i] on the z-face
/// between cells k−1 and k (k in [0, nz]). m/s.
struct FaceVelocity {
  GridShape shape;
  std::vector<double> u, v, w;
  explicit FaceVelocity(const GridShape& s = {})
      : shape(s),
        u(size_t(s.nx + 1) * size_t(s.ny) * size_t(s.nz), 0.0),
        v(size_t(s.nx) * size_t(s.ny + 1) * size_t(s.nz), 0.0),
        w(size_t(s.nx) * size_t(s.ny) * size_t(s.nz + 1), 0.0) {}
  size_t iu(int i, int j, int k) const { return (size_t(k) * size_t(shape.ny) + size_t(j)) * size_t(shape.nx + 1) + size_t(i); }
  size_t iv(int i, int j, int k) const { return (size_t(k) * size_t(shape.ny + 1) + size_t(j)) * size_t(shape.nx) + size_t(i); }
  size_t iw(int i, int j, int k) const { return (size_t(k) * size_t(shape.ny) + size_t(j)) * size_t(shape.nx) + size_t(i); }
};

/// @brief Solid cells (terrain, obstacles): 1 where no air flows.
struct SolidMask {
  GridShape shape;
  std::vector<uint8_t> solid;
  explicit SolidMask(const GridShape& s = {}) : shape(s), solid(s.cells(), 0) {}
  bool at(int i, int j, int k) const { return solid[shape.index(i, j, k)] != 0; }
};

/// @brief The anelastic base state: dry density per cell row (ρ₀ at cell centres, j in
/// [0, ny)) and per face row (j in [0, ny]), kg/m³. A Boussinesq run holds it constant.
struct BaseState {
  std::vector<double> rho_cell, rho_face;
  std::vector<double> p_cell;      ///< hydrostatic pressure at cell centres, Pa (for the moist physics)
  std::vector<double> exner_cell;  ///< π = (p / p₀)^κ at cell centres: T = θ·π
};

}  // namespace wg::sim
