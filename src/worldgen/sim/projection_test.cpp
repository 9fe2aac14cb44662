// The pressure projection (SPEC.md §7a) against what it must do, whatever the solver: a
// random wind made divergence-free to the solver's tolerance (closed, periodic and open
// boxes, with solids, anelastic ρ₀ falling with height); a pure gradient removed entirely; a
// wind already divergence-free (from a discrete stream function) left as it was; solid faces
// and walls carrying no flow.
#include <worldgen/sim/projection.h>

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace wg::sim {
namespace {

GridShape shape(int nx, int ny, int nz) { return {nx, ny, nz, 100.0, Vec3d(0.0)}; }

BaseState anelastic(const GridShape& s) {
  BaseState b;
  for (int j = 0; j < s.ny; ++j) b.rho_cell.push_back(1.2 * std::exp(-(j + 0.5) * s.dx / 8000.0));
  for (int j = 0; j <= s.ny; ++j) b.rho_face.push_back(1.2 * std::exp(-j * s.dx / 8000.0));
  return b;
}

void randomise(FaceVelocity& u, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> d(-5.0, 5.0);
  for (auto* f : {&u.u, &u.v, &u.w})
    for (double& x : *f) x = d(rng);
}

double max_abs(const FaceVelocity& u) {
  double m = 0;
  for (auto* f : {&u.u, &u.v, &u.w})
    for (double x : *f) m = std::max(m, std::fabs(x));
  return m;
}

// the root mean square over fluid cells of |Σ_f ±ρ₀_f u_f| at the mean ρ₀, from the faces
// directly (closed box: every face between two fluid cells, walls and solids carry nothing)
double rms_divergence(const FaceVelocity& u, const SolidMask& solid, const BaseState& b) {
  const GridShape& s = u.shape;
  double sum = 0, rho = 0;
  int n = 0;
  for (int j = 0; j < s.ny; ++j) rho += b.rho_cell[size_t(j)] / s.ny;
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        if (solid.at(i, j, k)) continue;
        const double rc = b.rho_cell[size_t(j)];
        const double d = rc * (u.u[u.iu(i + 1, j, k)] - u.u[u.iu(i, j, k)]) + b.rho_face[size_t(j + 1)] * u.v[u.iv(i, j + 1, k)] -
                         b.rho_face[size_t(j)] * u.v[u.iv(i, j, k)] + rc * (u.w[u.iw(i, j, k + 1)] - u.w[u.iw(i, j, k)]);
        sum += d * d;
        ++n;
      }
  return std::sqrt(sum / n) / rho;
}

TEST(Projection, StopsAtTheDivergenceBound) {
  // a box walled by solid cells at its sides (and a ridge), so that every face of a fluid
  // cell is an inner face or closed, whatever the lateral setting
  const GridShape s = shape(14, 10, 12);
  SolidMask solid(s);
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i)
        if (i == 0 || k == 0 || i == s.nx - 1 || k == s.nz - 1 || (j < 3 && (i == 6 || i == 7))) solid.solid[s.index(i, j, k)] = 1;
  const BaseState b = anelastic(s);
  FaceVelocity strict(s), loose(s);
  randomise(strict, 11);
  PressureProjection p0(s, solid, Lateral::Periodic, b);
  p0.apply_walls(strict);
  loose = strict;
  const double before = rms_divergence(strict, solid, b);
  ASSERT_GT(before, 1.0);
  const ProjectionStats st0 = p0.project(strict);
  PressureProjection p1(s, solid, Lateral::Periodic, b, 1e-10, 1e-3);
  const ProjectionStats st1 = p1.project(loose);
  EXPECT_LT(rms_divergence(strict, solid, b), 1e-9 * before);
  const double left = rms_divergence(loose, solid, b);
  EXPECT_LE(left, 1e-3 * (1.0 + 1e-9)) << "the bound holds";
  EXPECT_GT(left, 1e-9 * before) << "and the solve stopped there, not at round-off";
  EXPECT_LT(st1.iterations, st0.iterations);
  EXPECT_TRUE(st1.converged);
}

TEST(Projection, RandomWindBecomesDivergenceFree) {
  const GridShape s = shape(12, 8, 10);
  SolidMask solid(s);
  // a ridge of solid cells along z
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < 3; ++j) solid.solid[s.index(5, j, k)] = solid.solid[s.index(6, j, k)] = 1;
  for (Lateral lat : {Lateral::Periodic, Lateral::Open}) {
    PressureProjection p(s, solid, lat, anelastic(s));
    FaceVelocity u(s);
    randomise(u, 3);
    p.apply_walls(u);
    const double before = p.max_divergence(u);
    EXPECT_GT(before, 1.0);
    const ProjectionStats st = p.project(u);
    EXPECT_LT(st.max_divergence, 1e-7 * before) << (lat == Lateral::Open ? "open" : "periodic");
    EXPECT_LT(st.iterations, 500);
    // walls and solid faces carry nothing
    for (int k = 0; k < s.nz; ++k)
      for (int i = 0; i < s.nx; ++i) {
        EXPECT_EQ(u.v[u.iv(i, 0, k)], 0.0);
        EXPECT_EQ(u.v[u.iv(i, s.ny, k)], 0.0);
      }
    for (int k = 0; k < s.nz; ++k) {
      EXPECT_EQ(u.u[u.iu(5, 1, k)], 0.0);
      EXPECT_EQ(u.u[u.iu(7, 1, k)], 0.0);
      EXPECT_EQ(u.v[u.iv(5, 3, k)], 0.0);
    }
    if (lat == Lateral::Periodic) {
      for (int k = 0; k < s.nz; ++k)
        for (int j = 0; j < s.ny; ++j) EXPECT_EQ(u.u[u.iu(0, j, k)], u.u[u.iu(s.nx, j, k)]);
    }
  }
}

TEST(Projection, APureGradientIsRemoved) {
  // u_f = ψ0_+ − ψ0_− inside a closed periodic box: all of it is gradient
  const GridShape s = shape(10, 6, 8);
  const SolidMask solid(s);
  BaseState b = anelastic(s);
  PressureProjection p(s, solid, Lateral::Periodic, b);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> d(-3.0, 3.0);
  std::vector<double> psi(s.cells());
  for (double& x : psi) x = d(rng);
  FaceVelocity u(s);
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        const double c = psi[s.index(i, j, k)];
        u.u[u.iu(i + 1, j, k)] = psi[s.index((i + 1) % s.nx, j, k)] - c;
        u.w[u.iw(i, j, k + 1)] = psi[s.index(i, j, (k + 1) % s.nz)] - c;
        if (j + 1 < s.ny) u.v[u.iv(i, j + 1, k)] = psi[s.index(i, j + 1, k)] - c;
      }
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j) u.u[u.iu(0, j, k)] = u.u[u.iu(s.nx, j, k)];
  for (int j = 0; j < s.ny; ++j)
    for (int i = 0; i < s.nx; ++i) u.w[u.iw(i, j, 0)] = u.w[u.iw(i, j, s.nz)];
  // the anelastic operator weighs faces by ρ₀: a gradient of ψ is what it removes only for
  // constant ρ₀ — use the Boussinesq base state here
  std::fill(b.rho_cell.begin(), b.rho_cell.end(), 1.0);
  std::fill(b.rho_face.begin(), b.rho_face.end(), 1.0);
  PressureProjection q(s, solid, Lateral::Periodic, b);
  const double before = max_abs(u);
  q.project(u);
  EXPECT_LT(max_abs(u), 1e-7 * before);
}

TEST(Projection, ADivergenceFreeWindIsLeftAsItWas) {
  // from a stream function in the x–y plane, zero on the walls: u = ∂ψ/∂y, v = −∂ψ/∂x on
  // faces, (ρ₀ u) divergence-free in the discrete sense when ρ₀ weighs the stream function
  const GridShape s = shape(16, 8, 4);
  const SolidMask solid(s);
  BaseState b = anelastic(s);
  PressureProjection p(s, solid, Lateral::Periodic, b);
  // ψ at cell corners (i, j) in [0, nx] × [0, ny], zero at j = 0 and j = ny, periodic in i
  std::vector<double> psi(size_t(s.nx + 1) * size_t(s.ny + 1), 0.0);
  for (int j = 1; j < s.ny; ++j)
    for (int i = 0; i <= s.nx; ++i) psi[size_t(j) * size_t(s.nx + 1) + size_t(i)] = std::sin(2 * M_PI * (i % s.nx) / s.nx) * std::sin(M_PI * j / s.ny) * 50.0;
  const auto P = [&](int i, int j) { return psi[size_t(j) * size_t(s.nx + 1) + size_t(i)]; };
  FaceVelocity u(s);
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i <= s.nx; ++i) u.u[u.iu(i, j, k)] = (P(i, j + 1) - P(i, j)) / b.rho_cell[size_t(j)];
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j <= s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) u.v[u.iv(i, j, k)] = -(P(i + 1, j) - P(i, j)) / b.rho_face[size_t(j)];
  const FaceVelocity before = u;
  EXPECT_LT(p.max_divergence(u), 1e-12);
  p.project(u);
  for (size_t n = 0; n < u.u.size(); ++n) EXPECT_NEAR(u.u[n], before.u[n], 1e-9);
  for (size_t n = 0; n < u.v.size(); ++n) EXPECT_NEAR(u.v[n], before.v[n], 1e-9);
}


// Solid cells take no part in the fluid's problem: a box whose bottom layer is solid (with a
// solid ridge on it) projects its air exactly as a box one layer lower does without that
// layer — the same ridge, the same ρ₀ — its wall where the solid layer's top was.
TEST(Projection, SolidCellsLeaveTheAirsSolutionAsIfAbsent) {
  const GridShape tall = shape(12, 7, 10), low = shape(12, 6, 10);
  const BaseState bt = anelastic(tall);
  BaseState bl;
  for (int j = 0; j < low.ny; ++j) bl.rho_cell.push_back(bt.rho_cell[size_t(j) + 1]);
  for (int j = 0; j <= low.ny; ++j) bl.rho_face.push_back(bt.rho_face[size_t(j) + 1]);
  SolidMask st(tall), sl(low);
  for (int k = 0; k < tall.nz; ++k)
    for (int i = 0; i < tall.nx; ++i) st.solid[tall.index(i, 0, k)] = 1;
  for (int k = 2; k < 8; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 4; i < 7; ++i) st.solid[tall.index(i, j + 1, k)] = sl.solid[low.index(i, j, k)] = 1;
  for (Lateral lat : {Lateral::Periodic, Lateral::Open}) {
    FaceVelocity ut(tall), ul(low);
    randomise(ut, 11);
    // each face of the low box with the tall box's face above its solid layer
    const auto pairs = [&](auto&& f) {
      for (int k = 0; k < low.nz; ++k)
        for (int j = 0; j < low.ny; ++j)
          for (int i = 0; i <= low.nx; ++i) f(ul.u[ul.iu(i, j, k)], ut.u[ut.iu(i, j + 1, k)]);
      for (int k = 0; k < low.nz; ++k)
        for (int j = 0; j <= low.ny; ++j)
          for (int i = 0; i < low.nx; ++i) f(ul.v[ul.iv(i, j, k)], ut.v[ut.iv(i, j + 1, k)]);
      for (int k = 0; k <= low.nz; ++k)
        for (int j = 0; j < low.ny; ++j)
          for (int i = 0; i < low.nx; ++i) f(ul.w[ul.iw(i, j, k)], ut.w[ut.iw(i, j + 1, k)]);
    };
    pairs([](double& l, double t) { l = t; });
    PressureProjection pt(tall, st, lat, bt, 1e-13), pl(low, sl, lat, bl, 1e-13);
    pt.project(ut);
    pl.project(ul);
    const double scale = max_abs(ul);
    ASSERT_GT(scale, 1.0);
    double worst = 0.0;
    pairs([&](double l, double t) { worst = std::max(worst, std::fabs(l - t)); });
    EXPECT_LT(worst, 1e-9 * scale) << (lat == Lateral::Open ? "open" : "periodic");
  }
}

// Open sides: the Neumann problem needs as much air to leave as enters. The balance scales
// the outflow faces only (inflow kept as given) so that Σ ±ρ₀ u over the open faces is 0,
// and the projection then leaves every open face as balanced.
TEST(Projection, OpenFacesBalancedByScalingTheOutflow) {
  const GridShape s = shape(10, 6, 8);
  const BaseState b = anelastic(s);
  PressureProjection p(s, SolidMask(s), Lateral::Open, b);
  FaceVelocity u(s);
  randomise(u, 7);
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j) u.u[u.iu(0, j, k)] = 4.0, u.u[u.iu(s.nx, j, k)] = 1.0;  // 4 in, 1 out on x
  for (int j = 0; j < s.ny; ++j)
    for (int i = 0; i < s.nx; ++i) u.w[u.iw(i, j, 0)] = 0.5, u.w[u.iw(i, j, s.nz)] = 2.0;   // 0.5 in, 2 out on z
  // by hand: inflow 4·A_x + 0.5·A_z, outflow 1·A_x + 2·A_z per ρ-weighted face area, so the
  // outflow faces scale by (4 A_x + 0.5 A_z) / (A_x + 2 A_z)
  double ax = 0, az = 0;
  for (int j = 0; j < s.ny; ++j) ax += b.rho_cell[size_t(j)] * s.nz, az += b.rho_cell[size_t(j)] * s.nx;
  const double scale = (4.0 * ax + 0.5 * az) / (ax + 2.0 * az);
  FaceVelocity balanced = u;
  p.balance_open_faces(balanced);
  EXPECT_DOUBLE_EQ(balanced.u[u.iu(0, 2, 3)], 4.0);
  EXPECT_DOUBLE_EQ(balanced.w[u.iw(3, 2, 0)], 0.5);
  EXPECT_NEAR(balanced.u[u.iu(s.nx, 2, 3)], 1.0 * scale, 1e-12);
  EXPECT_NEAR(balanced.w[u.iw(3, 2, s.nz)], 2.0 * scale, 1e-12);
  const ProjectionStats st = p.project(u);
  EXPECT_LT(st.max_divergence, 1e-8);
  EXPECT_NEAR(u.u[u.iu(s.nx, 2, 3)], 1.0 * scale, 1e-12) << "the projection leaves open faces as balanced";
  EXPECT_DOUBLE_EQ(u.u[u.iu(0, 2, 3)], 4.0);
}

}  // namespace
}  // namespace wg::sim
