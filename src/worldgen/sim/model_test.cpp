// The whole model step (SPEC.md §7a) on the literature's set-ups: Robert (1993)'s dry warm
// bubble (1 × 1 km, θ = 300 K, θ' = 0.25 (1 + cos(π r / 250)) K within 250 m of a centre
// 350 m up; here 20 m cells, not Robert's 10 m, to keep the suite fast) rises and stays
// mirror-symmetric; a moist run conserves its water
// to round-off every step; two masses that never meet make no cloud.
#include <worldgen/sim/model.h>

#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include <worldgen/core/parallel.h>

namespace wg::sim {
namespace {

TEST(Model, RobertDryBubbleRisesAndStaysSymmetric) {
  ModelSetup set;
  set.shape = {50, 50, 1, 20.0, Vec3d(0.0)};
  set.lateral = Lateral::Periodic;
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
  for (int step = 0; step < 150; ++step) st = m.step(4.0);  // 600 s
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
  RecordProperty("centroid_rise_m", std::to_string(y1 - y0));
  RecordProperty("max_wind", std::to_string(st.max_wind));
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

TEST(Model, MassesThatNeverMeetMakeNoCloud) {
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
  // the tracers stay where they were and sum to 1 (no source, flux form)
  for (size_t c = 0; c < s.cells(); ++c) EXPECT_NEAR(m.tracers[0].v[c] + m.tracers[1].v[c], 1.0, 1e-9);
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

}  // namespace
}  // namespace wg::sim
