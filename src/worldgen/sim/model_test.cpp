// The whole model step (SPEC.md §7a) on the literature's set-ups: Robert (1993)'s dry warm
// bubble (1 × 1 km, θ = 300 K, θ' = 0.25 (1 + cos(π r / 250)) K within 250 m of a centre
// 350 m up, 10 m cells, 600 s) rises and stays mirror-symmetric; a moist run conserves its water
// to round-off every step; two masses make cloud where they meet and none where they do not.
#include <worldgen/sim/model.h>

#include <worldgen/sim/dynamics.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <cstring>

#include <gtest/gtest.h>

#include <worldgen/core/parallel.h>

namespace wg::sim {
namespace {

TEST(Model, RobertDryBubbleRisesAndStaysSymmetric) {
  ModelSetup set;
  set.shape = {100, 100, 1, 10.0, Vec3d(0.0)};
  set.lateral = Lateral::Periodic;
  // solved to round-off: a residual divergence of 1e-6 m/s is not mirror-symmetric, and the
  // shear at the bubble's edges grows it to a tenth of the perturbation in 600 s
  set.pressure_tolerance = 0.0;
  Model m(set);
  const GridShape& s = m.shape();
  const auto perturbation = [&](int i, int j) {
    const double x = (i + 0.5) * s.dx - 500.0, y = (j + 0.5) * s.dx - 350.0, r = std::hypot(x, y);
    return r <= 250.0 ? 0.25 * (1.0 + std::cos(M_PI * r / 250.0)) : 0.0;
  };
  for (int j = 0; j < s.ny; ++j)
    for (int i = 0; i < s.nx; ++i) m.moist.theta.at(i, j, 0) = 300.0 + perturbation(i, j);
  m.start();
  const auto centroid = [&] {
    double w = 0, wy = 0;
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        const double t = std::max(m.moist.theta.at(i, j, 0) - 300.0, 0.0);
        w += t;
        wy += t * (j + 0.5) * s.dx;
      }
    return wy / w;
  };
  const double y0 = centroid();
  StepStats st;
  for (int step = 0; step < 300; ++step) st = m.step(2.0);  // 600 s
  const double y1 = centroid();
  EXPECT_NEAR(y0, 350.0, 5.0);
  EXPECT_GT(y1 - y0, 150.0) << "the bubble rises (centroid " << y0 << " → " << y1 << " m)";
  EXPECT_LT(st.max_divergence, 1e-6);
  // mirror symmetry about x = 500 m
  double asym = 0, peak = 0;
  for (int j = 0; j < s.ny; ++j)
    for (int i = 0; i < s.nx / 2; ++i) {
      asym = std::max(asym, std::fabs(m.moist.theta.at(i, j, 0) - m.moist.theta.at(s.nx - 1 - i, j, 0)));
      peak = std::max(peak, std::fabs(m.moist.theta.at(i, j, 0) - 300.0));
    }
  EXPECT_LT(asym, 1e-3 * peak) << "asymmetry " << asym << " K of " << peak << " K";
  std::printf("[ Robert bubble ] 600 s: centroid %.0f → %.0f m, max wind %.2f m/s, asymmetry %.1e K of %.3f K\n", y0, y1, st.max_wind, asym,
              peak);
}

TEST(Model, MoistBubbleConservesWaterEveryStep) {
  ModelSetup set;
  set.shape = {40, 40, 1, 50.0, Vec3d(0.0)};
  Model m(set);
  const GridShape& s = m.shape();
  for (int j = 0; j < s.ny; ++j)
    for (int i = 0; i < s.nx; ++i) {
      const double x = (i + 0.5) * s.dx - 1000.0, y = (j + 0.5) * s.dx - 500.0, r = std::hypot(x, y);
      const double T = m.moist.theta.at(i, j, 0) * m.base().exner_cell[size_t(j)];
      const double qvs = saturation_mixing_ratio(T, m.base().p_cell[size_t(j)]);
      m.moist.qv.at(i, j, 0) = (r < 300.0 ? 1.02 : 0.8) * qvs;  // a supersaturated core in moist air
      if (r < 300.0) m.moist.theta.at(i, j, 0) += 1.0;
    }
  m.start();
  double worst = 0, condensed = 0;
  for (int step = 0; step < 100; ++step) {
    const StepStats st = m.step(2.0);
    condensed += st.micro.condensed;
    worst = std::max(worst, m.water_drift());
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(condensed, 0.0);
}

TEST(Model, MassesOfOneTemperatureBelowSaturationMakeNoCloudWhereTheyMeet) {
  // a moist mass and a dry one side by side in stable air (θ rising 4 K/km), both well
  // below saturation: the density current where they meet mixes them, but a mixture of
  // unsaturated air of one temperature stays unsaturated, and no cloud forms
  ModelSetup set;
  set.shape = {30, 20, 1, 100.0, Vec3d(0.0)};
  set.theta_bar = [](double y) { return 300.0 + 0.004 * y; };
  set.tracers = 2;
  Model m(set);
  const GridShape& s = m.shape();
  for (int j = 0; j < s.ny; ++j)
    for (int i = 0; i < s.nx; ++i) {
      const double T = m.moist.theta.at(i, j, 0) * m.base().exner_cell[size_t(j)];
      const double qvs = saturation_mixing_ratio(T, m.base().p_cell[size_t(j)]);
      m.moist.qv.at(i, j, 0) = (i < s.nx / 2 ? 0.5 : 0.2) * qvs;
      m.tracers[i < s.nx / 2 ? 0 : 1].at(i, j, 0) = 1.0;
    }
  m.start();
  for (int step = 0; step < 60; ++step) m.step(5.0);
  double qc = 0;
  for (double x : m.moist.qc.v) qc = std::max(qc, x);
  EXPECT_EQ(qc, 0.0);
  // the tracers stay where they were and sum to 1 (no source, flux form) up to what the
  // projection's divergence bound δ lets through: a uniform field changes by at most
  // Δt·δ/Δx a step where the divergence left is δ/Δx, so by N·Δt·δ/Δx in N steps if every
  // step's added up (9e-5 here; measured 4e-5); a broken flux moves it by O(1)
  double worst = 0;
  for (size_t c = 0; c < s.cells(); ++c) worst = std::max(worst, std::fabs(m.tracers[0].v[c] + m.tracers[1].v[c] - 1.0));
  std::printf("[ tracers ] 60 steps at the default divergence bound: max |sum - 1| = %.2e\n", worst);
  EXPECT_LT(worst, 60 * 5.0 * set.pressure_tolerance / s.dx);
}

TEST(Model, TwoMassesMakeCloudOnlyWhereTheyMeet) {
  // The paper's mechanism alone: two masses at 90 % relative humidity, 280 and 300 K, in dry
  // air of 290 K (30 %), carried by a uniform 5 m/s wind over a periodic domain without
  // gravity (no buoyancy, no lifting: p is 1000 hPa everywhere, so T = θ). Mixed in equal
  // parts they hold 0.9 (q_vs(280) + q_vs(300)) / 2 = 0.012808 of vapour at 290 K, where
  // q_vs = 0.012072 (SPEC §7a's formula): 106 %. Each mixed with the dry air stays below
  // saturation (the mixing lines run below the convex saturation curve). Placed apart, with
  // dry air between them, they never meet and make no cloud; placed side by side, the same
  // masses meet and make cloud where both tracers are.
  const auto qvs = [](double T) { return 3.8e-3 * std::exp(17.27 * (T - 273.0) / (T - 36.0)); };
  EXPECT_NEAR(0.9 * (qvs(280.0) + qvs(300.0)) / 2.0 / qvs(290.0), 1.061, 0.001);
  struct Result {
    double qc_max, overlap_max, qc_where_met, qc_where_not;
  };
  const auto run = [&](int a0, int b0) {
    ModelSetup set;
    set.shape = {60, 4, 1, 100.0, Vec3d(0.0)};
    set.constants.g = 0.0;
    set.theta_bar = [](double) { return 290.0; };
    set.tracers = 2;
    set.rain = false;
    Model m(set);
    const GridShape& s = m.shape();
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        const bool a = i >= a0 && i < a0 + 15, b = i >= b0 && i < b0 + 15;
        const double T = a ? 280.0 : b ? 300.0 : 290.0;
        m.moist.theta.at(i, j, 0) = T;
        m.moist.qv.at(i, j, 0) = (a || b ? 0.9 : 0.3) * qvs(T);
        if (a) m.tracers[0].at(i, j, 0) = 1.0;
        if (b) m.tracers[1].at(i, j, 0) = 1.0;
      }
    for (double& u : m.wind.u) u = 5.0;
    m.start();
    EXPECT_NEAR(m.base().p_cell[size_t(s.ny - 1)], 100000.0, 1e-6);
    Result r{0, 0, 0, 0};
    for (int step = 0; step < 60; ++step) {  // 600 s: 3 km, half the domain
      m.step(10.0);
      for (size_t c = 0; c < s.cells(); ++c) {
        const double both = m.tracers[0].v[c] * m.tracers[1].v[c];
        r.qc_max = std::max(r.qc_max, m.moist.qc.v[c]);
        r.overlap_max = std::max(r.overlap_max, both);
        if (both > 0.05) r.qc_where_met = std::max(r.qc_where_met, m.moist.qc.v[c]);
        if (both < 1e-3) r.qc_where_not = std::max(r.qc_where_not, m.moist.qc.v[c]);
      }
    }
    return r;
  };
  const Result apart = run(5, 35), met = run(15, 30);
  std::printf("[ masses ] apart: max q_c %.2e, max tracer product %.2e; side by side: max q_c %.2e (%.2e where both are, %.2e "
              "where their product is under 1e-3)\n",
              apart.qc_max, apart.overlap_max, met.qc_max, met.qc_where_met, met.qc_where_not);
  EXPECT_EQ(apart.qc_max, 0.0);
  EXPECT_LT(apart.overlap_max, 1e-6) << "the masses stayed apart";
  EXPECT_GT(met.overlap_max, 0.2) << "the masses met";
  EXPECT_EQ(met.qc_where_not, 0.0) << "cloud only where both masses are (their tracers' product over 1e-3)";
  // along the mixing line the adjusted condensate is largest, 0.000273, at 41 % of the warm
  // mass (SPEC's q_vs, Newton to convergence, outside this code; 0.000250 at half and half).
  // The transport limits θ, q_v and q_c each on its own, so once cloud has formed a cell's
  // conserved pair (θ_l, q_t) may leave the line a little: the bound is a check on overshoot,
  // not a law (measured 9 % under it)
  EXPECT_GT(met.qc_where_met, 0.5 * 2.728e-4);
  EXPECT_LT(met.qc_where_met, 2.728e-4 * (1.0 + 1e-3));
}

}  // namespace
}  // namespace wg::sim


namespace wg::sim {
namespace {

TEST(Model, SameStateWithOneAndTwoThreads) {
  const auto run = [](int threads) {
    ThreadLimit limit(threads);
    ModelSetup set;
    set.shape = {24, 20, 8, 100.0, Vec3d(0.0)};
    set.tracers = 1;
    Model m(set);
    const GridShape& s = m.shape();
    for (int k = 0; k < s.nz; ++k)
      for (int j = 0; j < s.ny; ++j)
        for (int i = 0; i < s.nx; ++i) {
          const double T = m.moist.theta.at(i, j, k) * m.base().exner_cell[size_t(j)];
          const bool core = std::hypot(i - 12.0, j - 5.0) < 4.0 && k > 1 && k < 6;
          m.moist.qv.at(i, j, k) = (core ? 1.01 : 0.85) * saturation_mixing_ratio(T, m.base().p_cell[size_t(j)]);
          if (core) m.moist.theta.at(i, j, k) += 1.5, m.tracers[0].at(i, j, k) = 1.0;
        }
    m.start();
    for (int step = 0; step < 20; ++step) m.step(3.0);
    std::vector<double> all;
    for (const auto* f : {&m.moist.theta.v, &m.moist.qv.v, &m.moist.qc.v, &m.moist.qr.v, &m.tracers[0].v, &m.wind.u, &m.wind.v, &m.wind.w,
                          &m.precipitation})
      all.insert(all.end(), f->begin(), f->end());
    return all;
  };
  const std::vector<double> one = run(1), two = run(2);
  ASSERT_EQ(one.size(), two.size());
  EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(double)), 0);
}

TEST(Model, GravityWavesDoNotGrowAtLongSteps) {
  // a stable box (Γ = 10 K/km: N = √(g Γ / θ) ≈ 0.018 s⁻¹) with a warm bump, stepped at
  // N·Δt ≈ 1: a forward–forward coupling of wind and θ amplifies each oscillation by
  // √(1 + N²Δt²) a step (×1.4: ×10⁷ in 50 steps); forward–backward keeps it bounded
  ModelSetup set;
  set.shape = {32, 32, 1, 200.0, Vec3d(0.0)};
  set.theta_bar = [](double y) { return 300.0 + 0.01 * y; };
  Model m(set);
  const GridShape& s = m.shape();
  for (int j = 0; j < s.ny; ++j)
    for (int i = 0; i < s.nx; ++i) {
      const double x = (i + 0.5) * s.dx - 3200.0, y = (j + 0.5) * s.dx - 3200.0;
      m.moist.theta.at(i, j, 0) += 0.5 * std::exp(-(x * x + y * y) / (2.0 * 600.0 * 600.0));
    }
  m.start();
  const double N = std::sqrt(9.81 * 0.01 / 332.0), dt = 1.0 / N;
  double early = 0.0, late = 0.0;
  for (int step = 0; step < 100; ++step) {
    const double w = m.step(dt).max_wind;
    ASSERT_TRUE(std::isfinite(w));
    (step < 50 ? early : late) = std::max(step < 50 ? early : late, w);
  }
  std::printf("[ gravity waves ] N·dt = 1: max wind %.3f m/s in steps 0–49, %.3f in 50–99\n", early, late);
  // a 0.5 K bump 600 m wide: about √(g·Δθ/θ·σ) ≈ 0.3 m/s; forward–forward reached 134 m/s
  EXPECT_GT(early, 0.05);  // it oscillates
  EXPECT_LT(early, 1.0);
  // also the default pressure tolerance's check: a solve stopped too early leaves ψ's slow
  // modes unsolved and feeds the wave (late 0.351, 0.364, 0.443, 0.520 m/s at 1e-5, 3e-5,
  // 5e-5, 1e-4 m/s, docs/decisions.md 71)
  EXPECT_LT(late, early);
}

TEST(Model, ANonFiniteWindIsReportedNotPassedOver) {
  // one NaN θ makes the buoyancy, then the pressure solve, then the wind NaN: the step's
  // max_wind must say so (the simulation's stability check reads it before the next step)
  ModelSetup set;
  set.shape = {12, 10, 6, 100.0, Vec3d(0.0)};
  Model m(set);
  m.start();
  EXPECT_TRUE(std::isfinite(m.step(2.0).max_wind));
  m.moist.theta.at(6, 5, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isnan(m.step(2.0).max_wind));
}

}  // namespace
}  // namespace wg::sim

namespace wg::sim {
namespace {

// Bryan & Fritsch (2002)'s saturated bubble in this model's thermodynamics: a saturated,
// moist-neutral atmosphere with r_t = 20 g/kg of total water and θ_e = 320 K at the ground
// (289.21 K in the lowest cell, 50 m up, with 11.5 g/kg of vapour and 8.5 of cloud water;
// built upward by lifting that saturated parcel, condensate kept), a +2 K cos² bubble
// of 2 km radius centred 2 km up in a 20 × 10 km box of 100 m cells, reversible (no rain),
// 1000 s. Their θ_e has c_pd + c_l r_t for c_p; this model's adjustment conserves
// T + (L_v / c_p) q_v with one c_p, so its θ_e is θ exp(L_v q_v / (c_p T)). It rises; its
// water is conserved to round-off and its energy drift is measured against the energy the
// bubble added.
TEST(Model, SaturatedBubbleRisesAndKeepsItsWaterAndEnergy) {
  const GridShape s{200, 100, 1, 100.0, Vec3d(0.0)};
  const Constants k;
  const double qt = 0.020;
  const auto theta_e = [&](double T, double p) {
    const double qvs = saturation_mixing_ratio(T, p);
    return T * std::pow(k.p0 / p, k.kappa) * std::exp(k.Lv * qvs / (k.cp * T));
  };
  // the moist adiabat on a base state, three passes (the base state depends on the θ it is built from)
  std::vector<double> theta(size_t(s.ny), 300.0), qv(size_t(s.ny)), qc(size_t(s.ny));
  double T0 = 0.0, exner0 = 0.0, p0 = 0.0;
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<double> row;
    const std::vector<double> th = theta;
    const BaseState b = hydrostatic_base(
        s, [&](double y) { return th[size_t(std::clamp(int(y / s.dx), 0, s.ny - 1))]; }, 100000.0, k, row);
    // the lowest cell's saturated T of θ_e = 320 K (θ_e grows with T: bisection)
    double lo = 270.0, hi = 310.0;
    for (int it = 0; it < 60; ++it) (theta_e(0.5 * (lo + hi), b.p_cell[0]) < 320.0 ? lo : hi) = 0.5 * (lo + hi);
    T0 = 0.5 * (lo + hi);
    const double qvs0 = saturation_mixing_ratio(T0, b.p_cell[0]);
    ASSERT_LT(qvs0, qt) << "saturated with cloud water at the ground";
    exner0 = b.exner_cell[0], p0 = b.p_cell[0];
    Adjusted a = saturation_adjustment(T0, qvs0, qt - qvs0, b.p_cell[0], k);  // saturated already: it stays
    for (int j = 0; j < s.ny; ++j) {
      if (j > 0) {
        const double th_prev = a.T / b.exner_cell[size_t(j - 1)];
        a = saturation_adjustment(th_prev * b.exner_cell[size_t(j)], a.qv, a.qc, b.p_cell[size_t(j)], k);
      }
      theta[size_t(j)] = a.T / b.exner_cell[size_t(j)];
      qv[size_t(j)] = a.qv;
      qc[size_t(j)] = a.qc;
    }
  }
  {  // the built column's lowest cell: θ_e = 320 K, r_t = 0.020, saturated
    const double T = theta[0] * exner0;
    EXPECT_NEAR(theta[0] * std::exp(k.Lv * qv[0] / (k.cp * T)), 320.0, 1e-6);
    EXPECT_NEAR(qv[0], saturation_mixing_ratio(T, p0), 1e-12);
    EXPECT_NEAR(qv[0] + qc[0], qt, 1e-15);
  }
  ModelSetup set;
  set.shape = s;
  set.rain = false;
  set.theta_bar = [theta, dx = s.dx, ny = s.ny](double y) { return theta[size_t(std::clamp(int(y / dx), 0, ny - 1))]; };
  struct Run {
    double y0, y1, worst, w_max, drift, added;
  };
  // the bubble over 1000 s in steps of dt
  const auto run = [&](double dt) {
    Model m(set);
    const auto fill = [&](bool bubble) {
      for (int j = 0; j < s.ny; ++j)
        for (int i = 0; i < s.nx; ++i) {
          const double x = (i + 0.5) * s.dx - 10000.0, y = (j + 0.5) * s.dx - 2000.0, r = std::hypot(x, y) / 2000.0;
          double th = theta[size_t(j)], v = qv[size_t(j)], c = qc[size_t(j)];
          if (bubble && r < 1.0) {
            // warmer by 2 cos²(πr/2) K at the same total water, then back to saturation
            th += 2.0 * std::pow(std::cos(0.5 * M_PI * r), 2.0);
            const Adjusted a = saturation_adjustment(th * m.base().exner_cell[size_t(j)], v, c, m.base().p_cell[size_t(j)], k);
            th = a.T / m.base().exner_cell[size_t(j)], v = a.qv, c = a.qc;
          }
          m.moist.theta.at(i, j, 0) = th;
          m.moist.qv.at(i, j, 0) = v;
          m.moist.qc.at(i, j, 0) = c;
        }
    };
    const auto energy = [&] {
      double e = 0;
      for (int j = 0; j < s.ny; ++j)
        for (int i = 0; i < s.nx; ++i) {
          const double T = m.moist.theta.at(i, j, 0) * m.base().exner_cell[size_t(j)];
          const double u = 0.5 * (m.wind.u[m.wind.iu(i, j, 0)] + m.wind.u[m.wind.iu(i + 1, j, 0)]);
          const double w = 0.5 * (m.wind.v[m.wind.iv(i, j, 0)] + m.wind.v[m.wind.iv(i, j + 1, 0)]);
          e += m.base().rho_cell[size_t(j)] * (k.cp * T + k.Lv * m.moist.qv.at(i, j, 0) + 0.5 * (u * u + w * w));
        }
      return e * s.cell_volume();
    };
    const auto centroid = [&] {
      double w = 0, wy = 0;
      for (int j = 0; j < s.ny; ++j)
        for (int i = 0; i < s.nx; ++i) {
          const double d = std::max(m.moist.theta.at(i, j, 0) - theta[size_t(j)], 0.0);
          w += d;
          wy += d * (j + 0.5) * s.dx;
        }
      return wy / w;
    };
    fill(false);
    const double e_still = energy();
    fill(true);
    m.start();
    const double e0 = energy(), y0 = centroid();
    double worst = 0, w_max = 0;
    for (int step = 0; step < int(std::lround(1000.0 / dt)); ++step) {
      const StepStats st = m.step(dt);
      worst = std::max(worst, m.water_drift());
      w_max = std::max(w_max, st.max_wind);
    }
    return Run{y0, centroid(), worst, w_max, (energy() - e0) / e0, (e0 - e_still) / e0};
  };
  const Run r = run(2.0);
  const double y0 = r.y0, y1 = r.y1, worst = r.worst, w_max = r.w_max, drift = r.drift;
  std::printf("[ saturated bubble ] θ_e 320 K at %.2f K; 1000 s: centroid %.0f → %.0f m, max wind %.1f m/s, water drift %.1e, "
              "energy drift %.2e of the whole (the bubble added %.2e)\n",
              T0, y0, y1, w_max, worst, drift, r.added);
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(y1 - y0, 1000.0) << "centroid " << y0 << " → " << y1 << " m";
  // the drift against what the bubble brought: losing its warmth, or doubling it, fails
  ASSERT_GT(r.added, 0.0);
  EXPECT_LT(std::fabs(drift), 0.05 * r.added) << "energy drift " << drift << " of the whole, the bubble's " << r.added;
  // The step's buoyancy acts on the air its vertical motion brings, saturated air condensing
  // as it rises (decision 69): in this moist-neutral atmosphere the rise then hardly depends on
  // the step (1 s: 3448 m, 2 s: 3467, 5 s: 3531; at 10 s, a Courant number near 1.1, 3639).
  // Displacing only θ, as a dry parcel, braked the updraft by the dry stability a step, in
  // proportion to Δt (in the earlier set-up of 200 m cells: 2660, 2442 and 2081 m at 1, 4 and
  // 10 s, 15 % apart from 4 to 10 s).
  const Run longer = run(5.0);
  EXPECT_NEAR((longer.y1 - longer.y0) / (y1 - y0), 1.0, 0.03) << "rise at Δt 5 s " << longer.y1 - longer.y0 << " m, at 2 s " << y1 - y0;
}


// A run saved after 10 steps and restored into a fresh model from the same setup continues
// exactly as the uninterrupted run (the resumable `worldgen simulate` rests on it).
TEST(Model, SavedStateContinuesBitForBit) {
  ModelSetup set;
  set.shape = {24, 16, 6, 100.0, Vec3d(0.0)};
  set.lateral = Lateral::Open;
  set.tracers = 1;
  const auto init = [&](Model& m) {
    const GridShape& s = m.shape();
    for (int k = 0; k < s.nz; ++k)
      for (int j = 0; j < s.ny; ++j)
        for (int i = 0; i < s.nx; ++i) {
          const double T = m.moist.theta.at(i, j, k) * m.base().exner_cell[size_t(j)];
          const bool core = std::hypot(i - 8.0, j - 4.0) < 3.0;
          m.moist.qv.at(i, j, k) = (core ? 1.02 : 0.9) * saturation_mixing_ratio(T, m.base().p_cell[size_t(j)]);
          if (core) m.moist.theta.at(i, j, k) += 2.0, m.tracers[0].at(i, j, k) = 1.0;
        }
    for (double& u : m.wind.u) u = 6.0;
    m.start();
  };
  const auto state = [](const Model& m) {
    std::vector<double> all;
    for (const auto* f : {&m.moist.theta.v, &m.moist.qv.v, &m.moist.qc.v, &m.moist.qr.v, &m.tracers[0].v, &m.wind.u, &m.wind.v, &m.wind.w,
                          &m.precipitation})
      all.insert(all.end(), f->begin(), f->end());
    all.push_back(m.water_in());
    return all;
  };
  Model whole(set);
  init(whole);
  for (int step = 0; step < 20; ++step) whole.step(4.0);

  Model first(set);
  init(first);
  for (int step = 0; step < 10; ++step) first.step(4.0);
  const std::string saved = first.save();
  Model resumed(set);
  init(resumed);
  resumed.restore(saved);
  for (int step = 0; step < 10; ++step) resumed.step(4.0);
  const std::vector<double> a = state(whole), b = state(resumed);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
  EXPECT_GT(whole.water_in(), 0.0) << "air came in through the open side";
  // a state of another grid is refused
  ModelSetup other = set;
  other.shape.nx = 20;
  Model wrong(other);
  EXPECT_THROW(wrong.restore(saved), std::invalid_argument);
  EXPECT_THROW(resumed.restore(saved.substr(0, saved.size() / 2)), std::invalid_argument);
}

}  // namespace
}  // namespace wg::sim
