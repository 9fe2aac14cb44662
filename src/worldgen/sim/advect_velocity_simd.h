// The wind's semi-Lagrangian step on rows of faces in SIMD lanes (advect_velocity_simd.cpp),
// for dynamics.cpp's advect_velocity where every lattice axis clamps (open sides).
#pragma once

#include <cstddef>

namespace wg::sim {

/// One face lattice: values at integer points [0, n) per axis (x fastest), point (0, 0, 0) at
/// `off` cells from the grid's origin.
struct SlLattice {
  const double* v = nullptr;
  int n[3] = {0, 0, 0};
  double off[3] = {0, 0, 0};
};
struct SlLattices {
  SlLattice lu, lv, lw;
};

/// @brief The semi-Lagrangian values of the first faces of row (j, k) of the u (kind 0), v (1)
/// or w (2) lattice, c = Δt/Δx and hc = c/2, written to out[0 … n): n, the largest multiple of
/// the vector's lanes not above `count`; the caller does the rest.
size_t sl_row_simd(const SlLattices& lattices, int kind, int j, int k, double c, double hc, double* out, size_t count);

}  // namespace wg::sim
