// The dry dynamics pieces (SPEC.md §7a) against closed forms: the hydrostatic base state of
// a constant θ (Exner falling linearly, π = π₀ − g y / (c_p θ)), the wind's self-advection
// keeping a uniform wind uniform and moving a shear layer by its own wind, and buoyancy
// from a warm cell, from condensate loading and from the step's displaced air (a dry line
// by its closed form; a saturated moist adiabat is neutral).
#include <worldgen/sim/dynamics.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <utility>

#include <gtest/gtest.h>

namespace wg::sim {
namespace {

TEST(Dynamics, HydrostaticBaseOfAConstantTheta) {
  const GridShape s{4, 50, 4, 100.0, Vec3d(0.0)};
  const Constants k;
  std::vector<double> th;
  const BaseState b = hydrostatic_base(s, [](double) { return 300.0; }, 100000.0, k, th);
  for (int j = 0; j < s.ny; ++j) {
    const double y = (j + 0.5) * s.dx, pi = 1.0 - k.g * y / (k.cp * 300.0);
    EXPECT_NEAR(b.exner_cell[size_t(j)], pi, 1e-12);
    EXPECT_NEAR(b.p_cell[size_t(j)], 100000.0 * std::pow(pi, 1.0 / k.kappa), 1e-6);
    EXPECT_NEAR(b.rho_cell[size_t(j)], b.p_cell[size_t(j)] / (k.Rd * 300.0 * pi), 1e-12);
  }
  // sea level: ρ = p / (R_d T) = 100000 / (287 · 300) = 1.1614 kg/m³
  EXPECT_NEAR(b.rho_face[0], 1.16144, 1e-5);
  EXPECT_GT(b.rho_face[0], b.rho_face[size_t(s.ny)]);
}

TEST(Dynamics, UniformWindStaysAndShearIsCarried) {
  const GridShape s{16, 8, 8, 50.0, Vec3d(0.0)};
  FaceVelocity u(s);
  std::fill(u.u.begin(), u.u.end(), 3.0);
  std::fill(u.w.begin(), u.w.end(), -1.5);
  advect_velocity(u, Lateral::Periodic, 10.0);
  for (double x : u.u) EXPECT_NEAR(x, 3.0, 1e-12);
  for (double x : u.w) EXPECT_NEAR(x, -1.5, 1e-12);
  for (double x : u.v) EXPECT_NEAR(x, 0.0, 1e-12);
  // w varying along x only, carried by a uniform u: after dt it is the profile shifted by u·dt
  FaceVelocity a(s);
  std::fill(a.u.begin(), a.u.end(), 5.0);
  for (int k = 0; k <= s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) a.w[a.iw(i, j, k)] = double(i);  // w = x/dx − 0.5 at the face centre
  advect_velocity(a, Lateral::Open, 5.0);  // moves 25 m = half a cell
  for (int i = 2; i < s.nx - 1; ++i) EXPECT_NEAR(a.w[a.iw(i, 3, 2)], double(i) - 0.5, 1e-12) << i;
}

// A wind linear in x, y and z, every component varying along every axis: trilinear sampling
// reproduces it exactly, so the midpoint backtrace has a closed form at each face centre p,
// u_new(p) = u(p − u(p − u(p)·Δt/2)·Δt) (its component), checked on faces two cells inside.
TEST(Dynamics, LinearWindIsCarriedByTheMidpointBacktraceExactly) {
  const GridShape s{10, 9, 11, 100.0, Vec3d(-500.0, 0.0, 200.0)};
  const double G[3][3] = {{2e-3, -1e-3, 1.5e-3}, {1e-3, 2.5e-3, -2e-3}, {-1.5e-3, 1e-3, 3e-3}};  // 1/s
  const Vec3d b(2.0, -0.5, 1.0);
  const auto wind = [&](const Vec3d& p) {
    const double x[3] = {p.x, p.y, p.z - 200.0};
    double r[3];
    for (int a = 0; a < 3; ++a) r[a] = b[a] + G[a][0] * x[0] + G[a][1] * x[1] + G[a][2] * x[2];
    return Vec3d(r[0], r[1], r[2]);
  };
  FaceVelocity u(s);
  const auto at = [&](double i, double j, double k) { return s.origin + Vec3d(i, j, k) * s.dx; };
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i <= s.nx; ++i) u.u[u.iu(i, j, k)] = wind(at(i, j + 0.5, k + 0.5)).x;
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j <= s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) u.v[u.iv(i, j, k)] = wind(at(i + 0.5, j, k + 0.5)).y;
  for (int k = 0; k <= s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) u.w[u.iw(i, j, k)] = wind(at(i + 0.5, j + 0.5, k)).z;
  const double dt = 20.0;  // at most ~0.6 of a cell
  const auto expected = [&](const Vec3d& p, int axis) {
    const Vec3d mid = p - wind(p) * (0.5 * dt);
    return wind(p - wind(mid) * dt)[axis];
  };
  FaceVelocity a = u;
  advect_velocity(a, Lateral::Open, dt);
  for (int k = 2; k < s.nz - 2; ++k)
    for (int j = 2; j < s.ny - 2; ++j)
      for (int i = 2; i < s.nx - 2; ++i) {
        EXPECT_NEAR(a.u[a.iu(i, j, k)], expected(at(i, j + 0.5, k + 0.5), 0), 1e-12) << i << " " << j << " " << k;
        EXPECT_NEAR(a.v[a.iv(i, j, k)], expected(at(i + 0.5, j, k + 0.5), 1), 1e-12) << i << " " << j << " " << k;
        EXPECT_NEAR(a.w[a.iw(i, j, k)], expected(at(i + 0.5, j + 0.5, k), 2), 1e-12) << i << " " << j << " " << k;
      }
}

// The rows' SIMD lanes (open sides) against the scalar loops: the same arithmetic, so the
// same bytes, for a rough wind strong enough to reach past the walls and open sides (every
// clamp) on a grid whose rows leave faces over for the scalar loops at any vector width.
TEST(Dynamics, SimdRowsGiveTheScalarLoopsBytes) {
  const GridShape s{13, 7, 9, 100.0, Vec3d(0.0)};
  FaceVelocity u(s);
  uint64_t h = 0x9e3779b97f4a7c15ull;
  const auto rough = [&](double scale) {  // splitmix64 → [−scale, scale)
    h += 0x9e3779b97f4a7c15ull;
    uint64_t z = h;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return scale * (double((z ^ (z >> 31)) >> 11) * 0x1.0p-53 * 2.0 - 1.0);
  };
  for (double& x : u.u) x = 4.0 + rough(12.0);
  for (double& x : u.v) x = rough(8.0);
  for (double& x : u.w) x = -2.0 + rough(12.0);
  FaceVelocity a = u, b = u;
  advect_velocity(a, Lateral::Open, 15.0, true);  // up to about 2.4 cells a step
  advect_velocity(b, Lateral::Open, 15.0, false);
  for (const auto& [x, y] : {std::pair{&a.u, &b.u}, std::pair{&a.v, &b.v}, std::pair{&a.w, &b.w}})
    EXPECT_EQ(std::memcmp(x->data(), y->data(), x->size() * sizeof(double)), 0);
  EXPECT_NE(std::memcmp(a.u.data(), u.u.data(), u.u.size() * sizeof(double)), 0);  // it moved
}

// The same on rows long enough for the lanes' corners to come from two loads and a permute
// where the lanes share their rows along y and z (a smooth wind moving less than a cell), and
// from gathers where they do not (the wind's sign changes along the rows, and a rough patch
// moves some faces more than a cell): every kind of vector, the same bytes as the scalar loops.
TEST(Dynamics, SimdRowsOfSharedRowsGiveTheScalarLoopsBytes) {
  const GridShape s{45, 9, 11, 100.0, Vec3d(0.0)};
  FaceVelocity u(s);
  const auto smooth = [&](double i, double j, double k, double a) { return a * std::sin(0.21 * i + 0.7 * j) * std::cos(0.33 * k + 0.4 * i); };
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i <= s.nx; ++i) u.u[u.iu(i, j, k)] = 2.0 + smooth(i, j, k, 3.0);
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j <= s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) u.v[u.iv(i, j, k)] = smooth(i + 3, j, k, 2.5);
  for (int k = 0; k <= s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) u.w[u.iw(i, j, k)] = -1.0 + smooth(i, j + 1, k, 2.0);
  for (int i = 20; i < 26; ++i) u.v[u.iv(i, 4, 5)] = 30.0, u.w[u.iw(i, 3, 6)] = -25.0;  // 3 cells a step
  FaceVelocity a = u, b = u;
  advect_velocity(a, Lateral::Open, 10.0, true);
  advect_velocity(b, Lateral::Open, 10.0, false);
  for (const auto& [x, y] : {std::pair{&a.u, &b.u}, std::pair{&a.v, &b.v}, std::pair{&a.w, &b.w}})
    EXPECT_EQ(std::memcmp(x->data(), y->data(), x->size() * sizeof(double)), 0);
  EXPECT_NE(std::memcmp(a.v.data(), u.v.data(), u.v.size() * sizeof(double)), 0);  // it moved
}

TEST(Dynamics, BuoyancyFromWarmthAndFromLoading) {
  const GridShape s{1, 4, 1, 100.0, Vec3d(0.0)};
  const SolidMask solid(s);
  const Constants k;
  MoistState m(s);
  std::fill(m.theta.v.begin(), m.theta.v.end(), 300.0);
  m.theta.v[1] = 303.0;  // 1 % warmer
  FaceVelocity u(s);
  add_buoyancy(u, m, solid, std::vector<double>(4, 300.0), 2.0, k);
  // faces between cells 0–1 and 1–2 each see half the warm cell's B = g · 0.01
  EXPECT_NEAR(u.v[u.iv(0, 1, 0)], 2.0 * 0.5 * k.g * 0.01, 1e-12);
  EXPECT_NEAR(u.v[u.iv(0, 2, 0)], 2.0 * 0.5 * k.g * 0.01, 1e-12);
  EXPECT_EQ(u.v[u.iv(0, 3, 0)], 0.0);
  EXPECT_EQ(u.v[u.iv(0, 0, 0)], 0.0);  // the ground
  // 1 g/kg of cloud water weighs: B = −g · 0.001 on its faces
  MoistState c(s);
  std::fill(c.theta.v.begin(), c.theta.v.end(), 300.0);
  c.qc.v[2] = 0.001;
  FaceVelocity w(s);
  add_buoyancy(w, c, solid, std::vector<double>(4, 300.0), 1.0, k);
  EXPECT_NEAR(w.v[w.iv(0, 3, 0)], -0.5 * k.g * 0.001, 1e-12);
  // and rain weighs as cloud water does, the two added: B = −g · (q_c + q_r)
  MoistState r(s);
  std::fill(r.theta.v.begin(), r.theta.v.end(), 300.0);
  r.qr.v[2] = 0.002;
  r.qc.v[1] = 0.0005, r.qr.v[1] = 0.0015;
  FaceVelocity x(s);
  add_buoyancy(x, r, solid, std::vector<double>(4, 300.0), 1.0, k);
  EXPECT_NEAR(x.v[x.iv(0, 3, 0)], -0.5 * k.g * 0.002, 1e-12);
  EXPECT_NEAR(x.v[x.iv(0, 1, 0)], -0.5 * k.g * 0.002, 1e-12);
  EXPECT_NEAR(x.v[x.iv(0, 2, 0)], -0.5 * k.g * (0.002 + 0.002), 1e-12);
}

TEST(Dynamics, BuoyancyActsOnTheDisplacedTheta) {
  // θ = 300 + 0.004·y (Γ = 4 K/km) and a cell-centred upward wind of 2 m/s: over dt = 5 s the
  // air each face sees has come up 10 m, so its θ is θ − 10·Γ = θ − 0.04 K (centred
  // differences are exact on a line); the bottom and top cells take their one-sided gradient
  const GridShape s{1, 6, 1, 100.0, Vec3d(0.0)};
  const SolidMask solid(s);
  const Constants k;
  MoistState m(s);
  for (int j = 0; j < s.ny; ++j) m.theta.v[size_t(j)] = 300.0 + 0.004 * (j + 0.5) * s.dx;
  FaceVelocity uw(s);
  for (int j = 0; j <= s.ny; ++j) uw.v[uw.iv(0, j, 0)] = 2.0;
  std::vector<double> bar(6);
  for (int j = 0; j < s.ny; ++j) bar[size_t(j)] = 300.0 + 0.004 * (j + 0.5) * s.dx;  // no perturbation …
  FaceVelocity u(s);
  const double dt = 5.0;
  add_buoyancy(u, m, solid, bar, dt, k, &uw);
  for (int j = 1; j < s.ny; ++j) {
    // … so the buoyancy is the displacement's alone: g·(−0.04)/θ̄ averaged over the two cells
    const double b = 0.5 * (k.g * -0.04 / bar[size_t(j - 1)] + k.g * -0.04 / bar[size_t(j)]);
    EXPECT_NEAR(u.v[u.iv(0, j, 0)], dt * b, 1e-12) << j;
  }
  // without a displacing wind, none
  FaceVelocity still(s);
  add_buoyancy(still, m, solid, bar, dt, k);
  for (double v : still.v) EXPECT_NEAR(v, 0.0, 1e-15);
}

TEST(Dynamics, DisplacedMoistAirCarriesItsWater) {
  // an unsaturated column (q_v = 5 g/kg falling 1 g/kg per km, far below saturation at 300 K)
  // with θ = 300 + 0.004·y and an upward wind of 2 m/s: over dt = 5 s each cell sees the air
  // from 10 m below, θ − 0.04 K and q_v + 1e-5, so θ_v = (θ − 0.04)(1 + 0.61 (q_v + 1e-5))
  const GridShape s{1, 6, 1, 100.0, Vec3d(0.0)};
  const SolidMask solid(s);
  const Constants k;
  std::vector<double> row;
  const BaseState base = hydrostatic_base(s, [](double) { return 300.0; }, 100000.0, k, row);
  MoistState m(s);
  std::vector<double> bar(6, 301.0);
  for (int j = 0; j < s.ny; ++j) {
    const double y = (j + 0.5) * s.dx;
    m.theta.v[size_t(j)] = 300.0 + 0.004 * y;
    m.qv.v[size_t(j)] = 0.005 - 1e-6 * y;
  }
  FaceVelocity uw(s);
  for (int j = 0; j <= s.ny; ++j) uw.v[uw.iv(0, j, 0)] = 2.0;
  FaceVelocity u(s);
  const double dt = 5.0;
  add_buoyancy(u, m, solid, bar, dt, k, &uw, &base);
  const auto B = [&](int j) {
    const double tv = (m.theta.v[size_t(j)] - 0.04) * (1.0 + 0.61 * (m.qv.v[size_t(j)] + 1e-5));
    return k.g * (tv - 301.0) / 301.0;
  };
  for (int j = 1; j < s.ny; ++j) EXPECT_NEAR(u.v[u.iv(0, j, 0)], dt * 0.5 * (B(j - 1) + B(j)), 1e-12) << j;
}

TEST(Dynamics, SaturatedMoistAdiabaticColumnIsNeutral) {
  // A saturated column of uniform θ_l = θ − (L_v / c_p π) q_c and total water q_t: the
  // reversible moist adiabat, along which a lifted parcel keeps both and condenses as it
  // rises, so it stays as warm as the air it reaches: displacing it adds no buoyancy. The dry
  // gradient of θ there is stable (latent heat makes θ grow upward), so displacing only θ
  // would brake every saturated updraft by dt·v·∂θ/∂y a step.
  const GridShape s{1, 10, 1, 100.0, Vec3d(0.0)};
  const SolidMask solid(s);
  const Constants k;
  std::vector<double> row;
  const BaseState base = hydrostatic_base(s, [](double) { return 290.0; }, 100000.0, k, row);
  MoistState m(s);
  const double theta_l = 288.0, qt = 0.015;
  for (int j = 0; j < s.ny; ++j) {
    const double pi = base.exner_cell[size_t(j)];
    const Adjusted a = saturation_adjustment(theta_l * pi, qt, 0.0, base.p_cell[size_t(j)], k);
    ASSERT_GT(a.qc, 1e-3) << j;  // saturated at every level
    m.theta.v[size_t(j)] = a.T / pi, m.qv.v[size_t(j)] = a.qv, m.qc.v[size_t(j)] = a.qc;
  }
  ASSERT_GT(m.theta.v[9] - m.theta.v[0], 1.0);  // θ grows upward: dry-stable
  FaceVelocity uw(s);
  for (int j = 0; j <= s.ny; ++j) uw.v[uw.iv(0, j, 0)] = 3.0;
  const std::vector<double> bar(10, 295.0);
  const double dt = 10.0;
  FaceVelocity moved(s), still(s), dry(s);
  add_buoyancy(moved, m, solid, bar, dt, k, &uw, &base);
  add_buoyancy(still, m, solid, bar, dt, k);
  add_buoyancy(dry, m, solid, bar, dt, k, &uw);
  for (int j = 1; j < s.ny; ++j) {
    EXPECT_NEAR(moved.v[moved.iv(0, j, 0)], still.v[still.iv(0, j, 0)], 1e-9) << j;
    // the dry displacement: 30 m of a gradient near 1.3 K per 100 m, −0.013 m/s or more
    EXPECT_LT(dry.v[dry.iv(0, j, 0)] - still.v[still.iv(0, j, 0)], -0.01) << j;
  }
}

}  // namespace
}  // namespace wg::sim
