// The moist physics step (SPEC.md §7a) against the conservation laws it must keep and the
// behaviour SPEC names: total water (aloft + collected) to 1e-12 relative over many steps,
// T + (L_v/c_p) q_v through the phase changes, rain that reaches the ground or lands on a
// solid face and never enters it, no cloud from unsaturated air, and SPEC's adjustment state
// reached inside a cell.
#include <worldgen/sim/microphysics.h>

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace wg::sim {
namespace {

GridShape shape(int nx, int ny, int nz, double dx = 100.0) { return {nx, ny, nz, dx, Vec3d(0.0)}; }

// a hydrostatic-ish base state: p from 1000 hPa falling with an 8 km scale height
BaseState base_state(const GridShape& s, const Constants& k = {}) {
  BaseState b;
  for (int j = 0; j < s.ny; ++j) {
    const double z = (j + 0.5) * s.dx;
    const double p = 100000.0 * std::exp(-z / 8000.0);
    b.p_cell.push_back(p);
    b.exner_cell.push_back(std::pow(p / k.p0, k.kappa));
    b.rho_cell.push_back(1.2 * std::exp(-z / 8000.0));
  }
  for (int j = 0; j <= s.ny; ++j) b.rho_face.push_back(1.2 * std::exp(-j * s.dx / 8000.0));
  return b;
}

double sum(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s;
}

TEST(Microphysics, WaterIsConservedToRoundOff) {
  const GridShape g = shape(8, 20, 6);
  SolidMask solid(g);
  for (int k = 0; k < g.nz; ++k)  // a hill
    for (int i = 2; i < 5; ++i)
      for (int j = 0; j < 4; ++j) solid.solid[g.index(i, j, k)] = 1;
  const BaseState b = base_state(g);
  MoistState s(g);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (size_t c = 0; c < g.cells(); ++c) {
    s.theta.v[c] = 290.0 + 10.0 * u(rng);
    s.qv.v[c] = 0.02 * u(rng);
    s.qc.v[c] = 0.003 * u(rng);
    s.qr.v[c] = 0.002 * u(rng);
  }
  for (size_t c = 0; c < g.cells(); ++c)
    if (solid.solid[c]) s.qv.v[c] = s.qc.v[c] = s.qr.v[c] = 0.0;
  std::vector<double> precip(size_t(g.nx * g.nz), 0.0);
  const double w0 = total_water(s, solid, b);
  double worst = 0, precipitated = 0;
  for (int step = 0; step < 200; ++step) {
    const MicrophysicsStats st = microphysics_step(s, solid, b, 10.0, precip);
    precipitated += st.precipitated;
    worst = std::max(worst, std::fabs(total_water(s, solid, b) + sum(precip) - w0) / w0);
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(precipitated, 0.0);
  EXPECT_NEAR(sum(precip), precipitated, 1e-12 * w0);
  // nothing inside the hill, ever; nothing negative
  for (size_t c = 0; c < g.cells(); ++c) {
    if (solid.solid[c]) {
      EXPECT_EQ(s.qr.v[c] + s.qc.v[c] + s.qv.v[c], 0.0);
    }
    EXPECT_GE(s.qr.v[c], 0.0);
    EXPECT_GE(s.qc.v[c], 0.0);
  }
  // rain landed on the hill's top (its columns) as well as beside it
  EXPECT_GT(precip[size_t(0) * size_t(g.nx) + 3], 0.0);
  EXPECT_GT(precip[size_t(0) * size_t(g.nx) + 0], 0.0);
}

TEST(Microphysics, PhaseChangesKeepMoistEnthalpy) {
  // no rain (nothing sediments): Σ ρ₀ (c_p T + L_v q_v) V is conserved by adjustment and evaporation
  const GridShape g = shape(4, 6, 4);
  const SolidMask solid(g);
  const BaseState b = base_state(g);
  const Constants k;
  MoistState s(g);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (size_t c = 0; c < g.cells(); ++c) {
    s.theta.v[c] = 285.0 + 15.0 * u(rng);
    s.qv.v[c] = 0.025 * u(rng);
    s.qc.v[c] = 0.0008 * u(rng);  // below the autoconversion threshold: no rain forms
  }
  const auto enthalpy = [&] {
    double e = 0;
    for (int kk = 0; kk < g.nz; ++kk)
      for (int j = 0; j < g.ny; ++j)
        for (int i = 0; i < g.nx; ++i) {
          const size_t c = g.index(i, j, kk);
          e += b.rho_cell[size_t(j)] * (k.cp * s.theta.v[c] * b.exner_cell[size_t(j)] + k.Lv * s.qv.v[c]);
        }
    return e;
  };
  const double e0 = enthalpy();
  std::vector<double> precip(size_t(g.nx * g.nz), 0.0);
  microphysics_step(s, solid, b, 5.0, precip);
  EXPECT_NEAR(enthalpy(), e0, 1e-12 * e0);
  EXPECT_EQ(sum(precip), 0.0);
}

TEST(Microphysics, ACellReachesTheSpecAdjustedState) {
  // one cell at 1000 hPa: T = 293.15 K, q_v = 0.020 → 296.906 K, 0.018493, 0.001507 (no rain
  // yet: the adjustment runs after the rain production, which starts from q_c = 0)
  const GridShape g = shape(1, 1, 1);
  const SolidMask solid(g);
  BaseState b;
  b.p_cell = {100000.0};
  b.exner_cell = {1.0};
  b.rho_cell = {1.2};
  b.rho_face = {1.2, 1.2};
  MoistState s(g);
  s.theta.v[0] = 293.15;
  s.qv.v[0] = 0.020;
  std::vector<double> precip(1, 0.0);
  microphysics_step(s, solid, b, 1e-9, precip);
  EXPECT_NEAR(s.theta.v[0], 296.906, 5e-4);
  EXPECT_NEAR(s.qv.v[0], 0.018493, 5e-7);
  EXPECT_NEAR(s.qc.v[0], 0.001507, 5e-7);
}

TEST(Microphysics, UnsaturatedAirMakesNoCloudAndRainFallsOut) {
  const GridShape g = shape(1, 30, 1, 100.0);
  const SolidMask solid(g);
  const BaseState b = base_state(g);
  MoistState s(g);
  for (int j = 0; j < g.ny; ++j) {
    s.theta.v[size_t(j)] = 300.0;
    s.qv.v[size_t(j)] = 0.5 * saturation_mixing_ratio(300.0 * b.exner_cell[size_t(j)], b.p_cell[size_t(j)]);
  }
  std::vector<double> precip(1, 0.0);
  for (int step = 0; step < 50; ++step) microphysics_step(s, solid, b, 10.0, precip);
  for (int j = 0; j < g.ny; ++j) EXPECT_EQ(s.qc.v[size_t(j)], 0.0);
  // rain put high in saturated air falls out, all of it, within a few times its fall time
  MoistState r(g);
  for (int j = 0; j < g.ny; ++j) {
    r.theta.v[size_t(j)] = 300.0;
    r.qv.v[size_t(j)] = saturation_mixing_ratio(300.0 * b.exner_cell[size_t(j)], b.p_cell[size_t(j)]);  // no evaporation
  }
  r.qr.v[20] = 0.002;
  const double w_rain = b.rho_cell[20] * 0.002 * g.cell_volume();
  std::vector<double> p2(1, 0.0);
  MicrophysicsStats st{};
  for (int step = 0; step < 200; ++step) st = microphysics_step(r, solid, b, 10.0, p2);
  // 2 km at ≥ 3 m/s: well within 2000 s; what is left aloft is the upwind tail only
  EXPECT_NEAR(p2[0], w_rain, 1e-3 * w_rain);
  EXPECT_GE(st.sediment_substeps, 1);
}

}  // namespace
}  // namespace wg::sim
