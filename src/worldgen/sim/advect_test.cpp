// Flux-form transport (SPEC.md §7a): conservation of Σ ρ₀ q V to round-off in an anelastic
// flow made divergence-free by construction (the discrete curl of a random vector potential on
// the cell edges), uniform fields staying uniform, positivity and monotonicity at the stated
// Courant limit, second-order convergence of a Gaussian in a uniform wind, open sides that
// fill the box with the inflow value while the returned boundary mass closes the budget, solid
// cells never read or written, and the same bytes whatever the thread count. The expectations
// come from the conservation laws and closed forms, not from the routine's own output.
#include <worldgen/sim/advect.h>
#include <worldgen/sim/advect_face_line.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <span>
#include <atomic>
#include <thread>
#include <utility>

#include <gtest/gtest.h>

#include <worldgen/core/parallel.h>
#include <worldgen/core/rng.h>

namespace wg::sim {
namespace {

GridShape shape_of(int nx, int ny, int nz, double dx) {
  GridShape s;
  s.nx = nx;
  s.ny = ny;
  s.nz = nz;
  s.dx = dx;
  return s;
}

/// ρ₀ = 1.2 exp(−y / H), falling by e² over the box.
BaseState anelastic_base(const GridShape& s) {
  const double H = 0.5 * s.ny * s.dx;
  BaseState b;
  for (int j = 0; j < s.ny; ++j) b.rho_cell.push_back(1.2 * std::exp(-(j + 0.5) * s.dx / H));
  for (int j = 0; j <= s.ny; ++j) b.rho_face.push_back(1.2 * std::exp(-j * s.dx / H));
  return b;
}

BaseState boussinesq_base(const GridShape& s) {
  BaseState b;
  b.rho_cell.assign(size_t(s.ny), 1.0);
  b.rho_face.assign(size_t(s.ny + 1), 1.0);
  return b;
}

/// A half-open box of nodes [lo, hi) in cell units: edges inside or on it get no potential, so
/// no mass crosses the faces of the cells [lo, hi − 1].
struct NodeBox {
  int i0 = 0, j0 = 0, k0 = 0, i1 = -1, j1 = -1, k1 = -1;  // inclusive node ranges
  bool holds(int i, int j, int k) const { return i >= i0 && i <= i1 && j >= j0 && j <= j1 && k >= k0 && k <= k1; }
};

/// A random velocity with Σ_faces ρ₀ u · dA = 0 in every cell (to round-off): mass fluxes are
/// the discrete curl of a vector potential on the edges (A_x on x-edges at (i+½, j, k), A_y at
/// (i, j+½, k), A_z at (i, j, k+½)), periodic in x and z, zero on the walls' edges and on the
/// edges of the given node boxes. Every edge enters two faces of a cell with opposite signs.
FaceVelocity solenoidal_velocity(const GridShape& s, const BaseState& b, uint64_t seed, const std::vector<NodeBox>& closed = {}) {
  const int nx = s.nx, ny = s.ny, nz = s.nz;
  Pcg32 rng(seed);
  auto blocked = [&](int i, int j, int k) {
    for (const NodeBox& n : closed)
      if (n.holds(i, j, k)) return true;
    return false;
  };
  // edge potentials, indexed with periodic i and k
  std::vector<double> ax(size_t(nx) * size_t(ny + 1) * size_t(nz)), ay(size_t(nx) * size_t(ny) * size_t(nz)),
      az(size_t(nx) * size_t(ny + 1) * size_t(nz));
  auto e = [&](int i, int j, int k, int njj) { return (size_t((k + nz) % nz) * size_t(njj) + size_t(j)) * size_t(nx) + size_t((i + nx) % nx); };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const bool wall = j == 0 || j == ny;
        // x-edge (i+½, j, k) lies on nodes (i, j, k) and (i+1, j, k); z-edge on (i, j, k), (i, j, k+1)
        ax[e(i, j, k, ny + 1)] = wall || blocked(i, j, k) || blocked(i + 1, j, k) ? 0.0 : rng.next_double() - 0.5;
        az[e(i, j, k, ny + 1)] = wall || blocked(i, j, k) || blocked(i, j, k + 1) ? 0.0 : rng.next_double() - 0.5;
        if (j < ny) ay[e(i, j, k, ny)] = blocked(i, j, k) || blocked(i, j + 1, k) ? 0.0 : rng.next_double() - 0.5;
      }
  auto Ax = [&](int i, int j, int k) { return ax[e(i, j, k, ny + 1)]; };
  auto Ay = [&](int i, int j, int k) { return ay[e(i, j, k, ny)]; };
  auto Az = [&](int i, int j, int k) { return az[e(i, j, k, ny + 1)]; };
  FaceVelocity v(s);
  const double area = s.dx * s.dx;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i <= nx; ++i)  // x-face at x = i: curl_x = ∂_y A_z − ∂_z A_y
        v.u[v.iu(i, j, k)] = ((Az(i, j + 1, k) - Az(i, j, k)) - (Ay(i, j, k + 1) - Ay(i, j, k))) / (b.rho_cell[size_t(j)] * area);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i < nx; ++i)  // y-face at y = j: curl_y = ∂_z A_x − ∂_x A_z
        v.v[v.iv(i, j, k)] = ((Ax(i, j, k + 1) - Ax(i, j, k)) - (Az(i + 1, j, k) - Az(i, j, k))) / (b.rho_face[size_t(j)] * area);
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)  // z-face at z = k: curl_z = ∂_x A_y − ∂_y A_x
        v.w[v.iw(i, j, k)] = ((Ay(i + 1, j, k) - Ay(i, j, k)) - (Ax(i, j + 1, k) - Ax(i, j, k))) / (b.rho_cell[size_t(j)] * area);
  return v;
}

void scale(FaceVelocity& v, double f) {
  for (auto* a : {&v.u, &v.v, &v.w})
    for (double& x : *a) x *= f;
}

/// The test's own budget: Σ ρ₀ q dx³ over fluid cells.
double mass_of(const ScalarField& q, const BaseState& b, const SolidMask* solid = nullptr) {
  double sum = 0.0;
  const GridShape& s = q.shape;
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i)
        if (!solid || !solid->at(i, j, k)) sum += b.rho_cell[size_t(j)] * s.cell_volume() * q.at(i, j, k);
  return sum;
}

ScalarField random_field(const GridShape& s, uint64_t seed, double lo, double hi) {
  ScalarField q(s);
  Pcg32 rng(seed);
  for (double& x : q.v) x = lo + (hi - lo) * rng.next_double();
  return q;
}

// A 24 × 16 × 20 box of 50 m cells (odd sizes, so a transposed index shows).
const GridShape kBox = shape_of(24, 16, 20, 50.0);

// The face loop's fluxes against the limiters' textbook form: the upwind cell's value plus half
// its slope φ(r)·a, with a = q_up − q_behind, r = (q_down − q_up) / a and Koren 1993's
// φ = max(0, min(2r, (1 + 2r)/3, 2)), the MC's max(0, min(2r, (1 + r)/2, 2)), van Leer's
// (r + |r|)/(1 + |r|) and minmod's max(0, min(r, 1)); a missing behind cell (its bit of `ok`
// clear) or a = 0 gives the slope 0. 101 faces (vectors of 8 and 4 and a scalar remainder, as
// the run-time choice of loop has), both flow directions, extrema, flat sides and zeros of
// either sign (the loop's unit is built with finite math and no signed zeros).
TEST(Advect, FaceLoopFluxesMatchTheLimitersTextbookForm) {
  using Fn = void (*)(size_t, const double*, const uint8_t*, const double*, const double*, const double*, const double*, double*);
  const std::pair<Fn, double (*)(double)> limiters[] = {
      {detail::face_line_koren, [](double r) { return std::max(0.0, std::min({2.0 * r, (1.0 + 2.0 * r) / 3.0, 2.0})); }},
      {detail::face_line_mc, [](double r) { return std::max(0.0, std::min({2.0 * r, 0.5 * (1.0 + r), 2.0})); }},
      {detail::face_line_van_leer, [](double r) { return (r + std::abs(r)) / (1.0 + std::abs(r)); }},
      {detail::face_line_minmod, [](double r) { return std::max(0.0, std::min(r, 1.0)); }},
  };
  constexpr size_t n = 101;
  std::vector<double> F(n), qLL(n), qL(n), qR(n), qRR(n), G(n);
  std::vector<uint8_t> ok(n);
  Pcg32 rng(11);
  for (size_t t = 0; t < n; ++t) {
    const auto draw = [&] {
      switch (rng.next_u32() % 10) {
        case 0: return 0.0;
        case 1: return -0.0;
        case 2: return 1.0;
        default: return 2.0 * rng.next_double() - 0.5;
      }
    };
    F[t] = t % 5 == 4 ? 0.0 : (t % 2 ? 1.0 : -1.0) * (0.1 + rng.next_double());
    qLL[t] = draw(), qL[t] = draw(), qR[t] = draw(), qRR[t] = draw();
    ok[t] = uint8_t(rng.next_u32() % 4);
  }
  for (const auto& [fn, phi] : limiters) {
    fn(n, F.data(), ok.data(), qLL.data(), qL.data(), qR.data(), qRR.data(), G.data());
    for (size_t t = 0; t < n; ++t) {
      const bool pos = F[t] > 0.0;
      const double up = pos ? qL[t] : qR[t], down = pos ? qR[t] : qL[t], behind = pos ? qLL[t] : qRR[t];
      const bool there = pos ? (ok[t] & 1u) : (ok[t] & 2u);
      const double a = there ? up - behind : 0.0;
      const double slope = a == 0.0 ? 0.0 : phi((down - up) / a) * a;
      const double expect = F[t] * (up + 0.5 * slope);
      EXPECT_NEAR(G[t], expect, 1e-15 * (1.0 + std::abs(expect))) << "face " << t;
      EXPECT_TRUE(std::isfinite(G[t])) << "face " << t;
    }
  }
}

TEST(Advect, CourantNumberOfUniformWinds) {
  const GridShape s = shape_of(8, 6, 5, 10.0);
  const BaseState bq = boussinesq_base(s), an = anelastic_base(s);
  FaceVelocity v(s);
  std::fill(v.u.begin(), v.u.end(), 3.0);
  std::fill(v.w.begin(), v.w.end(), -2.0);
  AdvectDomain d{&bq};
  EXPECT_NEAR(max_courant(v, d, 0.5), (3.0 + 2.0) * 0.5 / 10.0, 1e-15);
  EXPECT_EQ(advect_substeps(v, d, 0.5), 1);
  EXPECT_EQ(advect_substeps(v, d, 2.1), 3);  // C = 1.05 → three steps of 0.35
  // an upward wind on the interior faces: cell j sends ρ_face(j+1) v dt dx² out of ρ_cell(j) dx³
  FaceVelocity up(s);
  for (int k = 0; k < s.nz; ++k)
    for (int j = 1; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) up.v[up.iv(i, j, k)] = 4.0;
  double expect = 0.0;
  for (int j = 0; j + 1 < s.ny; ++j) expect = std::max(expect, an.rho_face[size_t(j + 1)] * 4.0 * 0.5 / (an.rho_cell[size_t(j)] * 10.0));
  d.base = &an;
  EXPECT_NEAR(max_courant(up, d, 0.5), expect, 1e-15);
  // the walls carry nothing even if the velocity says so
  FaceVelocity wall(s);
  for (int k = 0; k < s.nz; ++k)
    for (int i = 0; i < s.nx; ++i) wall.v[wall.iv(i, 0, k)] = wall.v[wall.iv(i, s.ny, k)] = 9.0;
  EXPECT_EQ(max_courant(wall, d, 1.0), 0.0);
}

TEST(Advect, ConservesMassToRoundOffInAnAnelasticFlow) {
  const BaseState b = anelastic_base(kBox);
  FaceVelocity v = solenoidal_velocity(kBox, b, 11);
  const double dt = 10.0;
  AdvectDomain d{&b};
  scale(v, 0.45 / max_courant(v, d, dt));
  ScalarField q = random_field(kBox, 5, 0.001, 0.02);
  const double m0 = mass_of(q, b);
  double worst = 0.0;
  for (int n = 0; n < 200; ++n) {
    EXPECT_EQ(advect(q, v, d, dt), 0.0);  // nothing crosses periodic sides
    worst = std::max(worst, std::abs(mass_of(q, b) - m0) / m0);
  }
  EXPECT_LE(worst, 1e-12);
  EXPECT_GE(*std::min_element(q.v.begin(), q.v.end()), 0.0);
  std::printf("[ conservation ] 200 steps at C = 0.45: max |ΔM| / M = %.2e\n", worst);
  EXPECT_NEAR(total_mass(q, d), mass_of(q, b), 1e-14 * m0);
}

TEST(Advect, ConservesMassEvenWhenTheVelocityIsNotDivergenceFree) {
  // flux form: whatever a pressure solver leaves behind, what leaves a cell enters its neighbour
  const BaseState b = anelastic_base(kBox);
  FaceVelocity v(kBox);
  Pcg32 rng(3);
  for (auto* a : {&v.u, &v.v, &v.w})
    for (double& x : *a) x = rng.next_double() - 0.5;
  const double dt = 5.0;
  AdvectDomain d{&b};
  scale(v, 0.45 / max_courant(v, d, dt));
  ScalarField q = random_field(kBox, 6, 0.0, 1.0);
  const double m0 = mass_of(q, b);
  for (int n = 0; n < 100; ++n) advect(q, v, d, dt);
  EXPECT_LE(std::abs(mass_of(q, b) - m0) / m0, 1e-12);
  EXPECT_GE(*std::min_element(q.v.begin(), q.v.end()), 0.0);  // still positive-definite
}

TEST(Advect, UniformFieldStaysUniform) {
  const BaseState b = anelastic_base(kBox);
  FaceVelocity v = solenoidal_velocity(kBox, b, 12);
  const double dt = 10.0;
  AdvectDomain d{&b};
  scale(v, 0.45 / max_courant(v, d, dt));
  ScalarField q(kBox, 0.0123);
  for (int n = 0; n < 200; ++n) advect(q, v, d, dt);
  double dev = 0.0;
  for (double x : q.v) dev = std::max(dev, std::abs(x / 0.0123 - 1.0));
  EXPECT_LE(dev, 1e-12);
  std::printf("[ uniform      ] 200 steps: max |q/q0 - 1| = %.2e\n", dev);
}

/// The box of ones after 200 steps: its extremes (stages = 2: `advect`, else `advect_ssp`).
std::pair<double, double> box_extremes(const FaceVelocity& v, const BaseState& b, const GridShape& s, Limiter lim, double dt,
                                       int stages = 2, double* final_max = nullptr) {
  AdvectDomain d{&b};
  d.limiter = lim;
  ScalarField q(s, 0.0);
  for (int k = s.nz / 4; k < s.nz / 2; ++k)
    for (int j = s.ny / 4; j < 3 * s.ny / 4; ++j)
      for (int i = s.nx / 3; i < 2 * s.nx / 3; ++i) q.at(i, j, k) = 1.0;
  double lo = 0.0, hi = 1.0;
  for (int n = 0; n < 200; ++n) {
    if (stages == 2) {
      advect(q, v, d, dt);
    } else {
      const AdvectField one{&q, {}};
      advect_ssp(std::span<const AdvectField>(&one, 1), v, d, dt, stages);
    }
    lo = std::min(lo, *std::min_element(q.v.begin(), q.v.end()));
    hi = std::max(hi, *std::max_element(q.v.begin(), q.v.end()));
  }
  if (final_max) *final_max = *std::max_element(q.v.begin(), q.v.end());
  return {lo, hi};
}

void expect_box_stays_within_bounds(const FaceVelocity& v, const BaseState& b, const GridShape& s, Limiter lim, double dt,
                                    int stages = 2) {
  double last = 0.0;
  const auto [lo, hi] = box_extremes(v, b, s, lim, dt, stages, &last);
  EXPECT_GE(lo, -1e-15);
  EXPECT_LE(hi, 1.0 + 1e-12);
  EXPECT_GT(last, 0.1);  // it did move and not vanish
}

TEST(Advect, BoxOfOnesStaysWithinZeroAndOneAtTheCourantLimit) {
  const BaseState b = anelastic_base(kBox);
  FaceVelocity v = solenoidal_velocity(kBox, b, 13);
  const double dt = 10.0;
  AdvectDomain d{&b};
  scale(v, kAdvectCourantLimit / max_courant(v, d, dt));
  for (Limiter lim : {Limiter::Koren, Limiter::MonotonizedCentral, Limiter::VanLeer, Limiter::Minmod})
    expect_box_stays_within_bounds(v, b, kBox, lim, dt);
  // a uniform diagonal wind, each cell sending half its mass per step (0.3 in x, 0.2 in z)
  const BaseState bq = boussinesq_base(kBox);
  FaceVelocity diag(kBox);
  std::fill(diag.u.begin(), diag.u.end(), 0.3 * kBox.dx / dt);
  std::fill(diag.w.begin(), diag.w.end(), 0.2 * kBox.dx / dt);
  expect_box_stays_within_bounds(diag, bq, kBox, Limiter::Koren, dt);
}

/// L1 error relative to the L1 norm after one period of a Gaussian (σ = L/10) carried by the
/// uniform wind (2, 0, 1) across an N × 1 × N periodic square, at Courant C (`advect`, or
/// `advect_ssp` with the given stages).
double gaussian_period_error(int N, Limiter lim, double C = 0.45, int stages = 2) {
  const double L = 1000.0, dx = L / N, sigma = L / 10.0;
  const GridShape s = shape_of(N, 1, N, dx);
  const BaseState b = boussinesq_base(s);
  FaceVelocity v(s);
  std::fill(v.u.begin(), v.u.end(), 2.0);
  std::fill(v.w.begin(), v.w.end(), 1.0);
  const double T = L / 1.0;  // x travels 2L, z travels L
  const int steps = int(std::ceil(T * 3.0 / (C * dx)));
  const double dt = T / steps;
  ScalarField q(s), q0(s);
  for (int k = 0; k < N; ++k)
    for (int i = 0; i < N; ++i) {
      const double x = (i + 0.5) * dx - 0.5 * L, z = (k + 0.5) * dx - 0.5 * L;
      q0.at(i, 0, k) = q.at(i, 0, k) = std::exp(-(x * x + z * z) / (2.0 * sigma * sigma));
    }
  AdvectDomain d{&b};
  d.limiter = lim;
  const AdvectField one{&q, {}};
  for (int n = 0; n < steps; ++n) {
    if (stages == 2) advect(q, v, d, dt);
    else advect_ssp(std::span<const AdvectField>(&one, 1), v, d, dt, stages);
  }
  double err = 0.0, norm = 0.0;
  for (size_t c = 0; c < q.v.size(); ++c) {
    err += std::abs(q.v[c] - q0.v[c]);
    norm += std::abs(q0.v[c]);
  }
  return err / norm;
}

TEST(Advect, GaussianInAUniformWindConvergesAtSecondOrder) {
  // the default (Koren): L1 3.7e-2 at N = 64, factors 4.5 and 4.8; MC clips the peak harder
  // (7.7e-2, factors 2.8 and 3.5: order 1.5 to 1.8 at these resolutions)
  struct Case {
    Limiter limiter;
    const char* name;
    double bound64, factor;
  };
  for (const Case& c : {Case{Limiter::Koren, "Koren", 0.05, 4.0}, Case{Limiter::MonotonizedCentral, "MC", 0.1, 2.5}}) {
    const double e32 = gaussian_period_error(32, c.limiter), e64 = gaussian_period_error(64, c.limiter),
                 e128 = gaussian_period_error(128, c.limiter);
    std::printf("[ accuracy     ] %s: L1 %.3e / %.3e / %.3e at N = 32 / 64 / 128, factors %.2f, %.2f\n", c.name, e32, e64,
                e128, e32 / e64, e64 / e128);
    EXPECT_LT(e64, c.bound64) << c.name;
    EXPECT_GE(e32 / e64, c.factor) << c.name;
    EXPECT_GE(e64 / e128, std::max(c.factor, 3.0)) << c.name;
  }
}

TEST(Advect, SspStagesFollowTheCourantNumber) {
  // each of the s − 1 forward-Euler stages within kAdvectCourantLimit = 0.5
  EXPECT_EQ(ssp_stages(0.0), 2);
  EXPECT_EQ(ssp_stages(0.5), 2);
  EXPECT_EQ(ssp_stages(0.51), 3);
  EXPECT_EQ(ssp_stages(1.0), 3);
  EXPECT_EQ(ssp_stages(1.2), 4);
  EXPECT_EQ(ssp_stages(2.6), 7);
  const GridShape s = shape_of(8, 6, 5, 10.0);
  const BaseState bq = boussinesq_base(s);
  FaceVelocity v(s);
  std::fill(v.u.begin(), v.u.end(), 3.0);
  AdvectDomain d{&bq};
  EXPECT_EQ(advect_stages(v, d, 2.5), 3);  // C = 0.75
}

TEST(Advect, SspWithTwoStagesIsHeunsStep) {
  const BaseState b = anelastic_base(kBox);
  FaceVelocity v = solenoidal_velocity(kBox, b, 17);
  AdvectDomain d{&b};
  d.x = Lateral::Open;
  scale(v, 0.45 / max_courant(v, d, 2.0));
  ScalarField a = random_field(kBox, 7, 0.0, 1.0), a1 = a;
  const InflowValue ia = [](Side, int j) { return 0.3 + 0.01 * j; };
  const AdvectField one[] = {{&a, ia}};
  const double m = advect_ssp(one, v, d, 2.0, 2)[0];
  EXPECT_EQ(m, advect(a1, v, d, 2.0, ia));
  EXPECT_EQ(std::memcmp(a.v.data(), a1.v.data(), a.v.size() * sizeof(double)), 0);
}

TEST(Advect, SspStepsStayWithinBoundsUpToTheirCourantLimit) {
  // s stages carry a step of Courant (s − 1)·0.5 within [0, 1]; the same wind at 1.6 times
  // that bound undershoots, so the bound is what keeps the box positive
  const BaseState b = anelastic_base(kBox);
  const BaseState bq = boussinesq_base(kBox);
  const double dt = 10.0;
  for (int stages : {3, 4, 6}) {
    const double limit = (stages - 1) * kAdvectCourantLimit;
    FaceVelocity v = solenoidal_velocity(kBox, b, 13);
    AdvectDomain d{&b};
    scale(v, limit / max_courant(v, d, dt));
    expect_box_stays_within_bounds(v, b, kBox, Limiter::Koren, dt, stages);
    FaceVelocity diag(kBox);
    std::fill(diag.u.begin(), diag.u.end(), 0.6 * limit * kBox.dx / dt);
    std::fill(diag.w.begin(), diag.w.end(), 0.4 * limit * kBox.dx / dt);
    expect_box_stays_within_bounds(diag, bq, kBox, Limiter::Koren, dt, stages);
    scale(diag, 1.6);
    EXPECT_LT(box_extremes(diag, bq, kBox, Limiter::Koren, dt, stages).first, -1e-6) << stages;
  }
}

TEST(Advect, SspConservesMassAndClosesTheOpenSidesBudget) {
  const BaseState b = anelastic_base(kBox);
  FaceVelocity v = solenoidal_velocity(kBox, b, 18);
  AdvectDomain d{&b};
  d.x = d.z = Lateral::Open;
  const double dt = 10.0;
  scale(v, 1.4 / max_courant(v, d, dt));  // four stages
  ScalarField q = random_field(kBox, 8, 0.001, 0.02);
  const double m0 = mass_of(q, b);
  double in = 0.0;
  const AdvectField one[] = {{&q, [](Side, int j) { return 0.005 + 0.001 * j; }}};
  for (int n = 0; n < 50; ++n) in += advect_ssp(one, v, d, dt, 4)[0];
  EXPECT_LE(std::abs(mass_of(q, b) - (m0 + in)) / m0, 1e-12);
  EXPECT_NE(in, 0.0);
  EXPECT_GE(*std::min_element(q.v.begin(), q.v.end()), 0.0);
}

TEST(Advect, SspGaussianConvergesAtSecondOrderAtTwiceTheCourantNumber) {
  // three stages at C = 0.9 (what Heun needs two sub-steps, four stages, for): second order,
  // and within 25 % of Heun's error at C = 0.45 (4.36e-2 against 3.69e-2 at N = 64: the
  // longer step's time error)
  const double e32 = gaussian_period_error(32, Limiter::Koren, 0.9, 3), e64 = gaussian_period_error(64, Limiter::Koren, 0.9, 3),
               e128 = gaussian_period_error(128, Limiter::Koren, 0.9, 3);
  const double heun64 = gaussian_period_error(64, Limiter::Koren);
  std::printf("[ accuracy     ] SSP-RK(3,2) at C = 0.9: L1 %.3e / %.3e / %.3e at N = 32 / 64 / 128, factors %.2f, %.2f (Heun at 0.45: %.3e)\n",
              e32, e64, e128, e32 / e64, e64 / e128, heun64);
  EXPECT_LT(e64, 0.05);
  EXPECT_GE(e32 / e64, 3.0);
  EXPECT_GE(e64 / e128, 3.0);
  EXPECT_LT(e64, 1.25 * heun64);
}

TEST(Advect, RowsOfZerosSkippedGiveTheSameBytes) {
  // a small blob in a box of zeros, an inflow on some rows of three open sides and solids:
  // the faces left out (their cells all 0) must give what computing them gives, bit for bit
  const BaseState b = anelastic_base(kBox);
  FaceVelocity v = solenoidal_velocity(kBox, b, 19, {NodeBox{3, 0, 3, 7, 5, 7}});
  SolidMask solid(kBox);
  for (int k = 3; k < 7; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 3; i < 7; ++i) solid.solid[kBox.index(i, j, k)] = 1;
  AdvectDomain d{&b, &solid};
  d.x = d.z = Lateral::Open;
  scale(v, 0.3 / max_courant(v, d, 4.0));
  const InflowValue in = [](Side side, int j) { return side != Side::ZMax && j >= 10 && j < 12 ? 0.004 : 0.0; };
  for (int stages : {2, 4}) {
    ScalarField q(kBox, 0.0);
    for (int k = 12; k < 15; ++k)
      for (int j = 6; j < 9; ++j)
        for (int i = 14; i < 18; ++i) q.at(i, j, k) = 0.01 * (1 + (i + j + k) % 3);
    ScalarField full = q;
    AdvectDomain every = d;
    every.skip_zero_rows = false;
    const AdvectField a[] = {{&q, in}}, c[] = {{&full, in}};
    double ma = 0.0, mc = 0.0;
    for (int n = 0; n < 8; ++n) {
      ma += advect_ssp(a, v, d, 4.0, stages)[0];
      mc += advect_ssp(c, v, every, 4.0, stages)[0];
    }
    EXPECT_EQ(ma, mc) << stages;
    EXPECT_NE(ma, 0.0) << stages;
    EXPECT_EQ(std::memcmp(q.v.data(), full.v.data(), q.v.size() * sizeof(double)), 0) << stages;
    size_t zeros = 0;
    for (double x : q.v) zeros += x == 0.0;
    EXPECT_GT(zeros, q.v.size() / 4) << stages;  // there were rows to skip
  }
}

TEST(Advect, AStepSharedOutBetweenThreadsGivesTheSameBytes) {
  // six fields taken in turn by two threads from one AdvectStep (as the weather model shares
  // them out beside its pressure solve) against advect_ssp moving them all on one
  const BaseState b = anelastic_base(kBox);
  FaceVelocity v = solenoidal_velocity(kBox, b, 20);
  AdvectDomain d{&b};
  d.x = Lateral::Open;
  scale(v, 1.2 / max_courant(v, d, 2.0));
  std::vector<ScalarField> mine, theirs;
  for (uint64_t f = 0; f < 6; ++f) mine.push_back(random_field(kBox, 30 + f, 0.0, 1.0));
  theirs = mine;
  const InflowValue in = [](Side, int j) { return 0.02 * j; };
  std::vector<AdvectField> a, c;
  for (size_t f = 0; f < 6; ++f) a.push_back({&mine[f], in}), c.push_back({&theirs[f], in});
  const std::vector<double> expect = advect_ssp(c, v, d, 2.0, 4);
  const AdvectStep step(v, d, 2.0, 4, 2);
  std::vector<double> got(6, 0.0);
  std::atomic<size_t> next{0};
  const auto take = [&](int slot) {
    for (size_t f = next++; f < 6; f = next++) got[f] = step.run(a[f], slot);
  };
  std::thread other(take, 1);
  take(0);
  other.join();
  EXPECT_EQ(got, expect);
  for (size_t f = 0; f < 6; ++f) EXPECT_EQ(std::memcmp(mine[f].v.data(), theirs[f].v.data(), mine[f].v.size() * sizeof(double)), 0) << f;
  EXPECT_THROW(step.run(a[0], 2), std::exception);  // a slot it does not have
}

TEST(Advect, AStepKeptBetweenStepsGivesTheSameBytes) {
  // one geometry and one AdvectStep set anew each step (as the weather model keeps them),
  // through winds of different strengths and stage counts and a step of dt = 0, against a
  // step made from the domain each time: its buffers kept from a longer or shorter step
  // before must not show
  const BaseState b = anelastic_base(kBox);
  SolidMask solid(kBox);
  for (int k = 0; k < kBox.nz; ++k)
    for (int i = 0; i < kBox.nx; ++i)
      for (int j = 0; j < 1 + (i + 2 * k) % 4; ++j) solid.solid[kBox.index(i, j, k)] = 1;
  for (int k = 5; k < 9; ++k)
    for (int j = 8; j < 11; ++j)
      for (int i = 10; i < 13; ++i) solid.solid[kBox.index(i, j, k)] = 1;
  AdvectDomain d{&b, &solid};
  d.x = d.z = Lateral::Open;
  const FaceVelocity base = solenoidal_velocity(kBox, b, 22);
  const AdvectGeometry geometry(kBox, d);
  EXPECT_EQ(geometry.shape().nx, kBox.nx);
  AdvectStep kept(geometry, 2);
  const ScalarField start = random_field(kBox, 40, 0.0, 1.0);
  ScalarField mine = start, theirs = start;
  const InflowValue in = [](Side side, int j) { return side == Side::XMin ? 0.01 * j : side == Side::ZMin ? 0.3 : 0.0; };
  const double dt = 3.0;
  const double unit = max_courant(base, d, dt);
  EXPECT_THROW(kept.run({&mine, in}), std::exception);  // no velocity set yet
  // slot by slot: 0 takes 2, 3 and 5 stages (its q2 made after its first step), 1 takes 4,
  // none (dt = 0) and 2
  int slot = 0;
  for (double courant : {0.4, 1.3, 0.9, 0.0, 1.6, 0.2}) {
    FaceVelocity v = base;
    scale(v, courant / unit);
    const double c = max_courant(v, geometry, dt);
    EXPECT_EQ(c, max_courant(v, d, dt)) << courant;
    const int stages = ssp_stages(c);
    const double h = courant == 0.0 ? 0.0 : dt;
    kept.set(v, h, stages);
    const double got = kept.run({&mine, in}, slot);
    const double expect = AdvectStep(v, d, h, stages).run({&theirs, in});
    EXPECT_EQ(got, expect) << courant;
    EXPECT_EQ(std::memcmp(mine.v.data(), theirs.v.data(), mine.v.size() * sizeof(double)), 0) << courant;
    slot = 1 - slot;
  }
  EXPECT_NE(std::memcmp(mine.v.data(), start.v.data(), mine.v.size() * sizeof(double)), 0);  // it moved
  const FaceVelocity other(shape_of(8, 8, 8, 50.0)), coarser(shape_of(kBox.nx, kBox.ny, kBox.nz, 2.0 * kBox.dx));
  for (const FaceVelocity* w : {&other, &coarser}) {  // another grid's wind
    EXPECT_THROW(kept.set(*w, dt, 2), std::exception);
    EXPECT_THROW(max_courant(*w, geometry, dt), std::exception);
  }
  EXPECT_THROW(kept.set(base, dt, 1), std::exception);
  EXPECT_THROW(kept.set(base, -1.0, 2), std::exception);
}

TEST(Advect, FirstInflowStepCarriesTheClosedFormMass) {
  // an empty box in a uniform wind +x: in one step ρ₀ q_in u dt dx² enters through each face of the
  // x = 0 side, nothing leaves (the front moves two cells at most)
  const GridShape s = shape_of(12, 6, 4, 20.0);
  const BaseState b = anelastic_base(s);
  FaceVelocity v(s);
  std::fill(v.u.begin(), v.u.end(), 3.0);
  AdvectDomain d{&b};
  d.x = Lateral::Open;
  ScalarField q(s, 0.0);
  const double dt = 2.0, q_in = 0.015;
  double expect = 0.0;
  for (int j = 0; j < s.ny; ++j) expect += s.nz * b.rho_cell[size_t(j)] * q_in * 3.0 * dt * s.dx * s.dx;
  const double got = advect(q, v, d, dt, [&](Side side, int) { return side == Side::XMin ? q_in : -1.0; });
  EXPECT_NEAR(got, expect, 1e-14 * expect);
  EXPECT_NEAR(mass_of(q, b), expect, 1e-14 * expect);
}

TEST(Advect, OpenSidesFillTheBoxWithTheInflowProfile) {
  // wind +x and −z varying with height (ρ₀ u constant along each row: divergence-free), x and z
  // open: the inflow sides are x = 0 and z = nz; the others must never be asked for their value
  const GridShape s = kBox;
  const BaseState b = anelastic_base(s);
  FaceVelocity v(s);
  auto u_of = [](int j) { return 2.0 + 0.25 * j; };
  auto w_of = [](int j) { return -1.0 - 0.1 * j; };
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i <= s.nx; ++i) v.u[v.iu(i, j, k)] = u_of(j);
  for (int k = 0; k <= s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) v.w[v.iw(i, j, k)] = w_of(j);
  AdvectDomain d{&b};
  d.x = d.z = Lateral::Open;
  auto q_in = [](int j) { return 0.02 - 0.001 * j; };
  const InflowValue inflow = [&](Side side, int j) { return side == Side::XMin || side == Side::ZMax ? q_in(j) : -1.0; };
  const double dt = 0.45 / max_courant(v, d, 1.0);
  ScalarField q = random_field(s, 9, 0.0, 0.03), flat(s, 0.01);  // flat: fed its own value, stays so
  double worst = 0.0, flat_dev = 0.0;
  // the slowest row crosses x in nx·dx / u(0) = 600 s; run ten crossings
  const int steps = int(std::ceil(10.0 * s.nx * s.dx / u_of(0) / dt));
  for (int n = 0; n < steps; ++n) {
    const double before = mass_of(q, b);
    const AdvectField both[] = {{&q, inflow}, {&flat, [](Side, int) { return 0.01; }}};
    const double in = advect(both, v, d, dt)[0];
    const double after = mass_of(q, b);
    worst = std::max(worst, std::abs(after - (before + in)) / std::max(before, after));
    for (double x : flat.v) flat_dev = std::max(flat_dev, std::abs(x / 0.01 - 1.0));
  }
  EXPECT_LE(worst, 1e-12);
  EXPECT_LE(flat_dev, 1e-12);
  double dev = 0.0;
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) dev = std::max(dev, std::abs(q.at(i, j, k) / q_in(j) - 1.0));
  EXPECT_LE(dev, 1e-12);
  std::printf("[ open sides   ] %d steps: budget residual %.2e, max |q/q_in - 1| = %.2e\n", steps, worst, dev);
}

TEST(Advect, SolidCellsAreNeverReadOrWrittenAndCarryNoMass) {
  const GridShape s = kBox;
  const BaseState b = anelastic_base(s);
  SolidMask solid(s);
  // a block in the air and a ridge on the ground across the periodic x seam
  std::vector<NodeBox> closed;
  for (int k = 6; k < 12; ++k)
    for (int j = 5; j < 10; ++j)
      for (int i = 8; i < 14; ++i) solid.solid[s.index(i, j, k)] = 1;
  closed.push_back({8, 5, 6, 14, 10, 12});
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i : {s.nx - 2, s.nx - 1, 0, 1}) solid.solid[s.index(i, j, k)] = 1;
  closed.push_back({0, 0, 0, 2, 3, s.nz});
  closed.push_back({s.nx - 2, 0, 0, s.nx, 3, s.nz});
  FaceVelocity v = solenoidal_velocity(s, b, 21, closed);
  const double dt = 10.0;
  AdvectDomain d{&b, &solid};
  scale(v, 0.45 / max_courant(v, d, dt));
  // what the caller might leave on faces of solid cells must not matter
  for (int k = 6; k < 12; ++k)
    for (int j = 5; j < 10; ++j) {
      v.u[v.iu(8, j, k)] = 1e3;
      v.u[v.iu(14, j, k)] = -1e3;
    }
  for (int k = 0; k < s.nz; ++k)
    for (int i = 0; i < s.nx; ++i) v.v[v.iv(i, 3, k)] = (i < 2 || i >= s.nx - 2) ? -1e3 : v.v[v.iv(i, 3, k)];
  ScalarField q = random_field(s, 8, 0.001, 0.02), flat(s, 0.007);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (size_t c = 0; c < s.cells(); ++c)
    if (solid.solid[c]) q.v[c] = flat.v[c] = nan;  // any read of a solid cell would spread
  const double m0 = mass_of(q, b, &solid);
  const ScalarField q_start = q;
  double worst = 0.0;
  for (int n = 0; n < 200; ++n) {
    const AdvectField both[] = {{&q, {}}, {&flat, {}}};
    advect(both, v, d, dt);
    worst = std::max(worst, std::abs(mass_of(q, b, &solid) - m0) / m0);
  }
  EXPECT_LE(worst, 1e-12);
  double dev = 0.0;
  size_t changed_inside = 0, changed_outside = 0;
  for (size_t c = 0; c < s.cells(); ++c) {
    if (solid.solid[c]) {
      changed_inside += std::memcmp(&q.v[c], &q_start.v[c], sizeof(double)) != 0 || !std::isnan(flat.v[c]);
    } else {
      EXPECT_TRUE(std::isfinite(q.v[c]));
      dev = std::max(dev, std::abs(flat.v[c] / 0.007 - 1.0));
      changed_outside += q.v[c] != q_start.v[c];
    }
  }
  EXPECT_EQ(changed_inside, 0u);
  EXPECT_GT(changed_outside, s.cells() / 2);
  EXPECT_LE(dev, 1e-12);  // the closed flow is still divergence-free around the solids
  EXPECT_NEAR(total_mass(q, d), mass_of(q, b, &solid), 1e-14 * m0);
}

TEST(Advect, TinyPeriodicGridsConserveAndStayUniform) {
  // one or two cells along an axis: the stencil wraps onto the cell itself or its one neighbour
  for (const GridShape& s : {shape_of(1, 1, 1, 10.0), shape_of(2, 3, 1, 10.0), shape_of(1, 2, 3, 10.0), shape_of(3, 1, 2, 10.0)}) {
    const BaseState b = anelastic_base(s);
    FaceVelocity v = solenoidal_velocity(s, b, 17);
    AdvectDomain d{&b};
    const double c = max_courant(v, d, 1.0);
    if (c > 0.0) scale(v, 0.45 / c);
    ScalarField q = random_field(s, 3, 0.0, 1.0), flat(s, 0.5);
    const double m0 = mass_of(q, b);
    for (int n = 0; n < 50; ++n) {
      const AdvectField both[] = {{&q, {}}, {&flat, {}}};
      advect(both, v, d, 1.0);
    }
    EXPECT_NEAR(mass_of(q, b), m0, 1e-13 * m0) << s.nx << "x" << s.ny << "x" << s.nz;
    for (double x : flat.v) EXPECT_NEAR(x, 0.5, 1e-13);
    for (double x : q.v) EXPECT_GE(x, 0.0);
  }
}

TEST(Advect, SeveralFieldsAtOnceMatchOneAtATime) {
  const BaseState b = anelastic_base(kBox);
  FaceVelocity v = solenoidal_velocity(kBox, b, 14);
  AdvectDomain d{&b};
  d.x = Lateral::Open;
  scale(v, 0.4 / max_courant(v, d, 1.0));
  ScalarField a = random_field(kBox, 1, 0.0, 1.0), c = random_field(kBox, 2, 0.0, 1.0);
  ScalarField a1 = a, c1 = c;
  const InflowValue ia = [](Side, int j) { return 0.1 * j; }, ic = [](Side s, int) { return s == Side::XMax ? 0.5 : 0.0; };
  const AdvectField both[] = {{&a, ia}, {&c, ic}};
  const std::vector<double> m = advect(both, v, d, 1.0);
  EXPECT_EQ(m[0], advect(a1, v, d, 1.0, ia));
  EXPECT_EQ(m[1], advect(c1, v, d, 1.0, ic));
  EXPECT_EQ(std::memcmp(a.v.data(), a1.v.data(), a.v.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(c.v.data(), c1.v.data(), c.v.size() * sizeof(double)), 0);
}

TEST(Advect, SubSteppedMatchesOneCallPerSubStep) {
  const BaseState b = anelastic_base(kBox);
  FaceVelocity v = solenoidal_velocity(kBox, b, 16);
  AdvectDomain d{&b};
  d.z = Lateral::Open;
  scale(v, 1.2 / max_courant(v, d, 3.0));  // three sub-steps of C = 0.4
  ScalarField a = random_field(kBox, 5, 0.0, 1.0), c = random_field(kBox, 6, 0.0, 1.0);
  ScalarField a1 = a, c1 = c;
  const InflowValue ia = [](Side, int j) { return 0.2 + 0.01 * j; };
  const AdvectField both[] = {{&a, ia}, {&c, {}}}, both1[] = {{&a1, ia}, {&c1, {}}};
  const std::vector<std::vector<double>> m = advect_substepped(both, v, d, 3.0, 3);
  ASSERT_EQ(m.size(), 3u);
  for (int sub = 0; sub < 3; ++sub) EXPECT_EQ(m[size_t(sub)], advect(both1, v, d, 1.0)) << sub;
  EXPECT_EQ(std::memcmp(a.v.data(), a1.v.data(), a.v.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(c.v.data(), c1.v.data(), c.v.size() * sizeof(double)), 0);
}

TEST(Advect, SameBytesWhateverTheThreadCount) {
  const BaseState b = anelastic_base(kBox);
  FaceVelocity v = solenoidal_velocity(kBox, b, 15);
  AdvectDomain d{&b};
  d.x = d.z = Lateral::Open;
  scale(v, 0.45 / max_courant(v, d, 1.0));
  auto run = [&](int threads) {
    ThreadLimit limit(threads);
    ScalarField q = random_field(kBox, 4, 0.0, 1.0);
    double in = 0.0;
    for (int n = 0; n < 20; ++n) in += advect(q, v, d, 1.0, [](Side, int j) { return 0.01 * j; });
    q.v.push_back(in);
    return q.v;
  };
  const std::vector<double> one = run(1), many = run(8);
  EXPECT_EQ(std::memcmp(one.data(), many.data(), one.size() * sizeof(double)), 0);
}

}  // namespace
}  // namespace wg::sim
