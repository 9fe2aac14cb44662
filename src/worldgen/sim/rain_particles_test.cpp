// Display rain (SPEC.md §7a): drop sizes follow Marshall–Palmer's exponential for the cell's
// rain rate (chi-square against the closed-form CDF 1 − e^{−λD}), counts follow the rain mass
// (their mean within three standard errors), fall speeds v(D), nothing in solids or dry
// cells, and the same seed gives the same drops.
#include <worldgen/sim/rain_particles.h>

#include <cmath>

#include <gtest/gtest.h>

#include <worldgen/render/test_chi_square.h>

namespace wg::sim {
namespace {

TEST(RainParticles, MarshallPalmerSizesCountsAndDeterminism) {
  const GridShape g{8, 8, 8, 100.0, Vec3d(0.0)};
  SolidMask solid(g);
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 8; ++k) solid.solid[g.index(i, 0, k)] = 1;
  BaseState b;
  b.rho_cell.assign(8, 1.0);
  b.rho_face.assign(9, 1.0);
  MoistState s(g);
  for (size_t c = 0; c < g.cells(); ++c) s.qr.v[c] = 1e-3;  // 1 g/m³ at ρ = 1: R = 1e-3·5.52·3600 ≈ 19.9 mm/h
  s.qr.v[g.index(3, 4, 3)] = 0.0;
  const auto drops = rain_particles(s, solid, b, nullptr, Lateral::Periodic, 42, 0.1003);
  // rain mass per fluid cell: 1e-3 · 1e6 m³ = 1000 kg → 100.3 drops expected per cell (100, and
  // 101 with probability 0.3), 447 rainy cells
  const double expected = 1000.0 * 0.1003 * (8 * 7 * 8 - 1);
  EXPECT_NEAR(double(drops.size()), expected, 3.0 * std::sqrt(447.0 * 0.3 * 0.7));  // binomial extra drops
  // sizes: exponential with λ = 4.1 R^−0.21
  const double R = 1e-3 * rain_terminal_velocity(1.0, 1e-3, 1.0) * 3600.0, lambda = 4.1 * std::pow(R, -0.21);
  constexpr int kBins = 40;
  const double dmax = 8.0 / lambda;
  std::vector<double> obs(kBins + 1, 0.0), exp_(kBins + 1, 0.0);
  for (const RainDrop& d : drops) {
    obs[size_t(std::min(int(d.diameter_mm / dmax * kBins), kBins))] += 1.0;
    // nothing inside the solid floor (y < 100 m) or in the dry cell
    EXPECT_GE(d.position.y, 100.0);
    EXPECT_FALSE(d.position.x >= 300 && d.position.x < 400 && d.position.y >= 400 && d.position.y < 500 && d.position.z >= 300 &&
                 d.position.z < 400);
  }
  const double n = double(drops.size());
  for (int bin = 0; bin < kBins; ++bin)
    exp_[size_t(bin)] = n * (std::exp(-lambda * dmax * bin / kBins) - std::exp(-lambda * dmax * (bin + 1) / kBins));
  exp_[kBins] = n * std::exp(-lambda * dmax);
  const auto chi = render::testing::chi_square(obs, exp_);
  EXPECT_LT(chi.stat, render::testing::chi_square_threshold(chi.dof)) << "chi2 " << chi.stat << " dof " << chi.dof;
  // fall speeds, and the same drops for the same seed
  EXPECT_NEAR(drops[7].velocity.y, -(9.65 - 10.3 * std::exp(-0.6 * drops[7].diameter_mm)), 1e-12);
  const auto again = rain_particles(s, solid, b, nullptr, Lateral::Periodic, 42, 0.1003);
  ASSERT_EQ(again.size(), drops.size());
  for (size_t i = 0; i < drops.size(); i += 97) EXPECT_EQ(again[i].position.x, drops[i].position.x);
  const auto other = rain_particles(s, solid, b, nullptr, Lateral::Periodic, 43, 0.1003);
  EXPECT_NE(other[0].position.x, drops[0].position.x);
}

}  // namespace
}  // namespace wg::sim
