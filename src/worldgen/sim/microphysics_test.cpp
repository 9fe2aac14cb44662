// The moist physics step (SPEC.md §7a) against the conservation laws it must keep and the
// behaviour SPEC names: total water (aloft + collected) to 1e-12 relative over many steps,
// T + (L_v/c_p) q_v through the phase changes, rain that reaches the ground or lands on a
// solid face and never enters it, no cloud from unsaturated air, and SPEC's adjustment state
// reached inside a cell.
#include <worldgen/sim/microphysics.h>

#include <array>
#include <cmath>
#include <random>
#include <stdexcept>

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

TEST(Microphysics, ClearAirSkippedByItsBlocksBoundIsDecidedAsTheAdjustmentDecides) {
  // clear cells of one row, warm and cold side by side in each block of 16, some far below
  // saturation, some just below, some just above: each must end as the adjustment alone
  // (SPEC's values are tested on it) takes it, bit for bit, whatever the block's bound skips
  const GridShape g = shape(40, 3, 2);
  const SolidMask solid(g);
  const BaseState b = base_state(g);
  MoistState s(g);
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const size_t c = g.index(i, j, k);
        s.theta.v[c] = i % 5 == 0 ? 272.0 : 296.0 + 0.1 * i;  // a cold cell in every five
        const double T = s.theta.v[c] * b.exner_cell[size_t(j)];
        const double rh[4] = {0.3, 0.999999, 1.000001, 0.9};
        s.qv.v[c] = rh[(i + k) % 4] * saturation_mixing_ratio(T, b.p_cell[size_t(j)]);
      }
  const MoistState start = s;
  std::vector<double> precip(size_t(g.nx * g.nz), 0.0);
  microphysics_step(s, solid, b, 10.0, precip, Constants{}, false, 0.0);
  int condensed = 0;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const size_t c = g.index(i, j, k);
        const double pi = b.exner_cell[size_t(j)];
        const Adjusted a = saturation_adjustment(start.theta.v[c] * pi, start.qv.v[c], 0.0, b.p_cell[size_t(j)]);
        EXPECT_EQ(s.qv.v[c], a.qv) << i << " " << j << " " << k;
        EXPECT_EQ(s.qc.v[c], a.qc) << i << " " << j << " " << k;
        EXPECT_EQ(s.theta.v[c], a.T / pi) << i << " " << j << " " << k;
        condensed += a.qc > 0.0;
      }
  EXPECT_GT(condensed, 10);  // the supersaturated cells did condense
}

TEST(Microphysics, ThePiecesInAnyOrderGiveTheStepsBytes) {
  // the model hands layers to whichever thread is free (decision 74): phase changes in any
  // order, then sedimentation in any order, must be the one-call step exactly
  const GridShape g = shape(9, 16, 7);
  SolidMask solid(g);
  for (int k = 0; k < g.nz; ++k)
    for (int i = 3; i < 6; ++i)
      for (int j = 0; j < 3; ++j) solid.solid[g.index(i, j, k)] = 1;
  const BaseState b = base_state(g);
  MoistState start(g);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (size_t c = 0; c < g.cells(); ++c) {
    if (solid.solid[c]) continue;
    start.theta.v[c] = 285.0 + 15.0 * u(rng);
    start.qv.v[c] = 0.018 * u(rng);
    start.qc.v[c] = u(rng) < 0.5 ? 0.0 : 0.002 * u(rng);
    start.qr.v[c] = u(rng) < 0.4 ? 0.0 : 0.003 * u(rng);
  }
  MoistState whole = start, pieces = start;
  std::vector<double> p_whole(size_t(g.nx * g.nz), 0.0), p_pieces = p_whole;
  const MicrophysicsStats a = microphysics_step(whole, solid, b, 10.0, p_whole, Constants{}, true, 2.5);
  MicrophysicsStep m(pieces, solid, b, 10.0, p_pieces, Constants{}, true, 2.5);
  ASSERT_EQ(m.layers_count(), g.nz);
  for (int k : {4, 0, 6, 2, 5, 1, 3}) m.phase_changes(k);
  m.begin_sedimentation();
  for (int k : {6, 3, 0, 5, 1, 4, 2}) m.sediment(k);
  const MicrophysicsStats p = m.finish();
  EXPECT_GT(a.sediment_substeps, 0);
  EXPECT_GT(a.precipitated, 0.0);
  EXPECT_EQ(a.condensed, p.condensed);
  EXPECT_EQ(a.rain_formed, p.rain_formed);
  EXPECT_EQ(a.evaporated, p.evaporated);
  EXPECT_EQ(a.precipitated, p.precipitated);
  EXPECT_EQ(a.sediment_substeps, p.sediment_substeps);
  EXPECT_EQ(a.phase_substeps, p.phase_substeps);
  EXPECT_EQ(p_whole, p_pieces);
  EXPECT_EQ(whole.theta.v, pieces.theta.v);
  EXPECT_EQ(whole.qv.v, pieces.qv.v);
  EXPECT_EQ(whole.qc.v, pieces.qc.v);
  EXPECT_EQ(whole.qr.v, pieces.qr.v);
}

TEST(Microphysics, WaterIsConservedToRoundOff) {
  for (const double phase_step : {0.0, 2.5}) {  // one step of each process, and four sub-steps
    SCOPED_TRACE(phase_step);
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
      const MicrophysicsStats st = microphysics_step(s, solid, b, 10.0, precip, Constants{}, true, phase_step);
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
  for (int step = 0; step < 200; ++step) microphysics_step(r, solid, b, 10.0, p2);
  // 2 km at ≥ 3 m/s: well within 2000 s; what is left aloft is the upwind tail only
  EXPECT_NEAR(p2[0], w_rain, 1e-3 * w_rain);
}

TEST(Microphysics, SedimentationSubCyclesToItsCourantLimit) {
  // SPEC §7a: 5 g/m³ of rain at the surface falls at 6.88 m/s, and the sub-steps keep
  // v_t·Δt ≤ 0.8·Δy: with 100 m cells a 60 s step needs ⌈6.88·60 / 80⌉ = 6 sub-steps (five
  // would move it 82.5 m), a 10 s step one (68.8 m)
  const GridShape g = shape(1, 30, 1, 100.0);
  const SolidMask solid(g);
  const BaseState b = base_state(g);
  const auto substeps = [&](double dt, double rain_g_m3) {
    MoistState s(g);
    for (int j = 0; j < g.ny; ++j) {
      s.theta.v[size_t(j)] = 300.0;
      // saturated: nothing evaporates or condenses before the rain falls
      s.qv.v[size_t(j)] = saturation_mixing_ratio(300.0 * b.exner_cell[size_t(j)], b.p_cell[size_t(j)]);
    }
    s.qr.v[0] = rain_g_m3 * 1e-3 / b.rho_cell[0];
    std::vector<double> precip(1, 0.0);
    return microphysics_step(s, solid, b, dt, precip).sediment_substeps;
  };
  EXPECT_EQ(substeps(60.0, 5.0), 6);
  EXPECT_EQ(substeps(10.0, 5.0), 1);
  EXPECT_EQ(substeps(120.0, 5.0), 11);  // 825.1 m: ten sub-steps would move it 82.5 m
  // 0.1 g/m³ falls at 4.03 m/s: ⌈4.03·60 / 80⌉ = 4 (three: 80.7 m)
  EXPECT_EQ(substeps(60.0, 0.1), 4);
}

// ---- the cell's processes over a long step (decision 68) -----------------------------------
// One cell at 1000 hPa, so tall (10⁷ m) that sedimentation takes ~1e-5 of its rain in 20 s:
// the step is the cell's processes alone. The reference integrates SPEC §7a's rates as
// ordinary differential equations with classical Runge–Kutta at 1 ms.

struct OneCell {
  GridShape g{1, 1, 1, 1e7, Vec3d(0.0)};
  SolidMask solid{g};
  BaseState b;
  OneCell() {
    b.p_cell = {100000.0};
    b.exner_cell = {1.0};
    b.rho_cell = {1.2};
    b.rho_face = {1.2, 1.2};
  }
  MoistState run(double T, double qv, double qc, double qr, double dt, double phase_step) const {
    MoistState s(g);
    s.theta.v[0] = T, s.qv.v[0] = qv, s.qc.v[0] = qc, s.qr.v[0] = qr;
    std::vector<double> precip(1, 0.0);
    microphysics_step(s, solid, b, dt, precip, Constants{}, true, phase_step);
    return s;
  }
};

template <size_t N, typename F>
std::array<double, N> rk4(std::array<double, N> y, double t_end, double h, F&& f) {
  const auto axpy = [](const std::array<double, N>& a, double c, const std::array<double, N>& d) {
    std::array<double, N> r;
    for (size_t i = 0; i < N; ++i) r[i] = a[i] + c * d[i];
    return r;
  };
  for (double t = 0.0; t < t_end - 1e-12; t += h) {
    const auto k1 = f(y), k2 = f(axpy(y, 0.5 * h, k1)), k3 = f(axpy(y, 0.5 * h, k2)), k4 = f(axpy(y, h, k3));
    for (size_t i = 0; i < N; ++i) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
  return y;
}

TEST(Microphysics, SubStepsFollowAccretionOverALongStep) {
  // saturated air with cloud and a little rain: rain production moves cloud to rain and
  // nothing else (the air stays saturated, T stays), dq_c/dt = −0.001·max(q_c − 0.001, 0) −
  // 2.2·q_c·q_r^0.875 with q_r = q_r0 + q_c0 − q_c. Accretion feeds on the rain it makes, so
  // one implicit step of 20 s with q_r held at its start value under-states it.
  const OneCell cell;
  const double T = 290.0, qv = saturation_mixing_ratio(T, 100000.0), qc0 = 0.003, qr0 = 0.0005, dt = 20.0;
  const auto ref = rk4<1>({qc0}, dt, 1e-3, [&](const std::array<double, 1>& y) {
    const double qc = y[0], qr = qr0 + qc0 - qc;
    return std::array<double, 1>{-(0.001 * std::max(qc - 0.001, 0.0) + 2.2 * qc * std::pow(qr, 0.875))};
  })[0];
  const double formed = qc0 - ref;
  ASSERT_GT(formed, 1e-4);  // a change well above the errors measured
  const auto error = [&](double phase_step) { return std::fabs(cell.run(T, qv, qc0, qr0, dt, phase_step).qc.v[0] - ref) / formed; };
  const double e1 = error(0.0), e8 = error(2.5), e16 = error(1.25);
  EXPECT_GT(e1, 0.1);     // one step: over a tenth of the rain formed is missing
  EXPECT_LT(e8, 0.25 * e1);
  EXPECT_LT(e8, 0.03);    // 2.5 s sub-steps: within 3 % of the rain formed
  // first order in the sub-step: halving it halves the error
  EXPECT_NEAR(e8 / e16, 2.0, 0.3);
  // the water moved is the water gained: q_c + q_r unchanged up to sedimentation's ~1e-5
  const MoistState s = cell.run(T, qv, qc0, qr0, dt, 2.5);
  EXPECT_NEAR(s.qc.v[0] + s.qr.v[0], qc0 + qr0, 1e-4 * (qc0 + qr0));
  EXPECT_NEAR(s.qv.v[0], qv, 1e-12);
}

TEST(Microphysics, SubStepsFollowRainEvaporationOverALongStep) {
  // rain falling into dry air: dq_r/dt = −E_r(ρ, q_r, q_v, q_vs(T)), q_v and T following
  // (dq_v = −dq_r, dT = −(L_v/c_p)·dq_v). E_r falls as the air moistens and cools and as the
  // rain thins, which one explicit step of 20 s at the starting rate does not see.
  const OneCell cell;
  const Constants k;
  const double lc = k.Lv / k.cp, T0 = 293.0, qv0 = 0.004, qr0 = 0.001, dt = 20.0, p = 100000.0, rho = 1.2;
  const auto ref = rk4<3>({qr0, qv0, T0}, dt, 1e-3, [&](const std::array<double, 3>& y) {
    const double e = rain_evaporation_rate(rho, y[0], y[1], saturation_mixing_ratio(y[2], p), p);
    return std::array<double, 3>{-e, e, -lc * e};
  });
  const double evaporated = qr0 - ref[0];
  ASSERT_GT(evaporated, 1e-5);
  const auto error = [&](double phase_step) { return std::fabs(cell.run(T0, qv0, 0.0, qr0, dt, phase_step).qr.v[0] - ref[0]) / evaporated; };
  const double e1 = error(0.0), e8 = error(2.5), e16 = error(1.25);
  EXPECT_LT(e8, 0.5 * e1);
  EXPECT_NEAR(e8 / e16, 2.0, 0.3);
  const MoistState s = cell.run(T0, qv0, 0.0, qr0, dt, 2.5);
  EXPECT_NEAR(s.theta.v[0], ref[2], 0.03 * lc * evaporated);
}

TEST(Microphysics, OneSubStepIsDcmipsImplicitStep) {
  // phase_step 0, or one at least Δt long: one step of Δt, SPEC §7a's rain production written
  // out as DCMIP's implicit step, q_c' = (q_c − Δt·0.001·(q_c − 0.001)) / (1 + Δt·2.2·q_r^0.875),
  // in saturated air (the adjustment then leaves q_v and T as they are)
  const OneCell cell;
  const double T = 290.0, qv = saturation_mixing_ratio(T, 100000.0), qc = 0.003, qr = 0.0005, dt = 10.0;
  const double expected = (qc - dt * 0.001 * (qc - 0.001)) / (1.0 + dt * 2.2 * std::pow(qr, 0.875));
  for (double ps : {0.0, 10.0, 25.0}) {
    SCOPED_TRACE(ps);
    const MoistState s = cell.run(T, qv, qc, qr, dt, ps);
    EXPECT_NEAR(s.qc.v[0], expected, 1e-15);
    EXPECT_NEAR(s.qr.v[0], qr + qc - expected, 1e-7);  // less what sedimentation takes, ~1e-5 of it
    EXPECT_NEAR(s.theta.v[0], T, 1e-9);
  }
  // a sub-step a little shorter than Δt makes two
  EXPECT_GT(std::fabs(cell.run(T, qv, qc, qr, dt, 9.99).qc.v[0] - expected), 1e-6);
}

TEST(Microphysics, ASubStepTooShortIsRefused) {
  const OneCell cell;
  EXPECT_THROW(cell.run(290.0, 0.01, 0.0, 0.0, 10.0, 1e-9), std::invalid_argument);
  EXPECT_THROW(cell.run(290.0, 0.01, 0.0, 0.0, 10.0, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace wg::sim
