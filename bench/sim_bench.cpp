// The weather model's cost (Google Benchmark; figures for the issue notes): one Model::step of
// a moist atmosphere — wind advection, buoyancy, projection, transport of θ, q_v, q_c, q_r and
// two tracers, moist physics — on grids from 32 × 16 × 32 to 96 × 24 × 96 (the valley at
// 250 m cells is about 0.7 M cells); items_per_second = cell updates per second, and the
// counter `s_per_sim_minute` = wall seconds per simulated minute at a 5 s step.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>

#include <worldgen/sim/advect.h>
#include <worldgen/sim/dynamics.h>
#include <worldgen/sim/microphysics.h>
#include <worldgen/sim/model.h>
#include <worldgen/sim/thermo.h>

namespace {

using namespace wg::sim;

void BM_ModelStep(benchmark::State& state) {
  const int n = int(state.range(0)), ny = int(state.range(1));
  ModelSetup set;
  set.shape = {n, ny, n, 250.0, wg::Vec3d(0.0)};
  set.theta_bar = [](double y) { return 300.0 + 0.003 * y; };
  set.tracers = 2;
  Model m(set);
  const GridShape& s = m.shape();
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        const double T = m.moist.theta.at(i, j, k) * m.base().exner_cell[size_t(j)];
        const double qvs = saturation_mixing_ratio(T, m.base().p_cell[size_t(j)]);
        const bool warm = i < s.nx / 2;
        m.moist.qv.at(i, j, k) = (warm ? 0.95 : 0.4) * qvs;
        if (warm) m.moist.theta.at(i, j, k) += 2.0;
        m.tracers[warm ? 0 : 1].at(i, j, k) = 1.0;
        m.wind.u[m.wind.iu(i, j, k)] = 5.0;
      }
  m.start();
  const double dt = 5.0;
  for (int i = 0; i < 3; ++i) m.step(dt);  // past the first projection's cold start
  for (auto _ : state) benchmark::DoNotOptimize(m.step(dt));
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(s.cells()));
  // seconds per simulated minute: the elapsed time over (iterations · dt / 60)
  state.counters["s_per_sim_minute"] =
      benchmark::Counter(double(state.iterations()) * dt / 60.0, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  // where a step's time goes (the last step's split)
  const StepStats st = m.step(dt);
  state.counters["wind_s"] = st.seconds_wind;
  state.counters["projection_s"] = st.seconds_projection;
  state.counters["transport_s"] = st.seconds_transport;
  state.counters["physics_s"] = st.seconds_physics;
  state.counters["cg_iterations"] = st.projection_iterations;
  state.counters["cells"] = double(s.cells());
}
BENCHMARK(BM_ModelStep)->Args({32, 16})->Args({64, 16})->Args({96, 24})->Unit(benchmark::kMillisecond)->UseRealTime();

// flux-form transport alone: one field on 64³ cells in a uniform diagonal wind at Courant 0.45
void BM_AdvectOneField(benchmark::State& state) {
  const GridShape s{64, 64, 64, 50.0, wg::Vec3d(0.0)};
  BaseState b;
  b.rho_cell.assign(64, 1.0);
  b.rho_face.assign(65, 1.0);
  FaceVelocity v(s);
  std::fill(v.u.begin(), v.u.end(), 2.0);
  std::fill(v.w.begin(), v.w.end(), 1.0);
  AdvectDomain d{&b};
  ScalarField q(s);
  for (size_t c = 0; c < q.v.size(); ++c) q.v[c] = 0.01 * double(c % 97) / 97.0;
  const double dt = 0.45 / max_courant(v, d, 1.0);
  for (auto _ : state) benchmark::DoNotOptimize(advect(q, v, d, dt));
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(s.cells()));
}
BENCHMARK(BM_AdvectOneField)->Unit(benchmark::kMillisecond)->UseRealTime();

// a step's transport set-up on the front's 250 m grid (120 × 36 × 128 cells, open sides,
// terrain in the lowest rows): the Courant number, then the mass fluxes of the step — from the
// domain each time (range 0 = 0), or over a geometry made once into a step kept between
// calls, as the model does (1)
void BM_AdvectPrepare(benchmark::State& state) {
  const GridShape s{120, 36, 128, 250.0, wg::Vec3d(0.0)};
  BaseState b;
  for (int j = 0; j < s.ny; ++j) b.rho_cell.push_back(1.2 * std::exp(-(j + 0.5) * 250.0 / 8000.0));
  for (int j = 0; j <= s.ny; ++j) b.rho_face.push_back(1.2 * std::exp(-j * 250.0 / 8000.0));
  SolidMask solid(s);
  for (int k = 0; k < s.nz; ++k)
    for (int i = 0; i < s.nx; ++i)
      for (int j = 0; j < 2 + int(4.0 * (1.0 + std::sin(0.05 * i) * std::cos(0.07 * k))); ++j) solid.solid[s.index(i, j, k)] = 1;
  FaceVelocity v(s);
  for (size_t c = 0; c < v.u.size(); ++c) v.u[c] = 8.0 + 8.0 * std::sin(0.001 * double(c));
  for (size_t c = 0; c < v.v.size(); ++c) v.v[c] = 1.5 * std::sin(0.0007 * double(c));
  for (size_t c = 0; c < v.w.size(); ++c) v.w[c] = 3.0 * std::cos(0.0013 * double(c));
  const AdvectDomain d{&b, &solid, Lateral::Open, Lateral::Open};
  const double dt = 10.0;
  if (state.range(0) == 0) {
    for (auto _ : state) {
      const int stages = ssp_stages(max_courant(v, d, dt));
      const AdvectStep step(v, d, dt, stages, 2);
      benchmark::DoNotOptimize(&step);
    }
  } else {
    const AdvectGeometry geometry(s, d);
    AdvectStep step(geometry, 2);
    for (auto _ : state) {
      step.set(v, dt, ssp_stages(max_courant(v, geometry, dt)));
      benchmark::DoNotOptimize(&step);
    }
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(s.cells()));
}
BENCHMARK(BM_AdvectPrepare)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// the wind's semi-Lagrangian step alone on the front's 250 m grid (120 × 36 × 128 cells, open
// sides) in a sheared, turning wind of up to 16 m/s at a 10 s step (Courant about 0.6)
void BM_AdvectVelocity(benchmark::State& state) {
  const GridShape s{120, 36, 128, 250.0, wg::Vec3d(0.0)};
  FaceVelocity v(s);
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i <= s.nx; ++i) {
        const double y = (j + 0.5) / s.ny, x = double(i) / s.nx, z = (k + 0.5) / s.nz;
        v.u[v.iu(i, j, k)] = 8.0 + 8.0 * y * std::sin(6.0 * z);
        if (i < s.nx) v.w[v.iw(i, j, k)] = 3.0 * std::cos(5.0 * x + 2.0 * y);
      }
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j <= s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) v.v[v.iv(i, j, k)] = 1.5 * std::sin(7.0 * i / s.nx) * std::sin(3.14159 * j / s.ny);
  for (auto _ : state) {
    FaceVelocity u = v;
    advect_velocity(u, Lateral::Open, 10.0);
    benchmark::DoNotOptimize(u.u.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(v.u.size() + v.v.size() + v.w.size()));
}
BENCHMARK(BM_AdvectVelocity)->Unit(benchmark::kMillisecond)->UseRealTime();

// the same into a wind kept from the last iteration (as the model steps): no copy, no allocation
void BM_AdvectVelocityInto(benchmark::State& state) {
  const GridShape s{120, 36, 128, 250.0, wg::Vec3d(0.0)};
  FaceVelocity v(s), out(s);
  for (size_t c = 0; c < v.u.size(); ++c) v.u[c] = 8.0 + 8.0 * std::sin(0.001 * double(c));
  for (size_t c = 0; c < v.v.size(); ++c) v.v[c] = 1.5 * std::sin(0.0007 * double(c));
  for (size_t c = 0; c < v.w.size(); ++c) v.w[c] = 3.0 * std::cos(0.0013 * double(c));
  for (auto _ : state) {
    advect_velocity(v, out, Lateral::Open, 10.0);
    benchmark::DoNotOptimize(out.u.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(v.u.size() + v.v.size() + v.w.size()));
}
BENCHMARK(BM_AdvectVelocityInto)->Unit(benchmark::kMillisecond)->UseRealTime();

// the moist physics alone (phase changes in 2.5 s sub-steps, sedimentation) at a 10 s step on
// the front's 250 m grid (120 × 36 × 128 cells): a saturated, cloudy quarter of the domain
// below 4.5 km, rain in half of it, the rest at 60 % humidity. Each iteration starts from
// that state again (the copy is outside the timing).
void BM_Microphysics(benchmark::State& state) {
  ModelSetup set;
  set.shape = {120, 36, 128, 250.0, wg::Vec3d(0.0)};
  set.theta_bar = [](double y) { return 295.0 + 0.004 * y; };
  Model m(set);
  const GridShape& s = m.shape();
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        const double T = m.moist.theta.at(i, j, k) * m.base().exner_cell[size_t(j)], p = m.base().p_cell[size_t(j)];
        const bool cloud = i < s.nx / 2 && k < s.nz / 2 && j < 18;
        m.moist.qv.at(i, j, k) = (cloud ? 1.0 : 0.6) * saturation_mixing_ratio(T, p);
        m.moist.qc.at(i, j, k) = cloud ? 0.0005 + 0.001 * double((i * 7 + k * 3) % 5) / 4.0 : 0.0;
        m.moist.qr.at(i, j, k) = cloud && i < s.nx / 4 ? 0.0004 : 0.0;
      }
  const MoistState start = m.moist;
  std::vector<double> precipitation(size_t(s.nx) * size_t(s.nz), 0.0);
  for (auto _ : state) {
    state.PauseTiming();
    m.moist = start;
    state.ResumeTiming();
    benchmark::DoNotOptimize(microphysics_step(m.moist, m.solid(), m.base(), 10.0, precipitation, Constants{}, true, 2.5));
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(s.cells()));
}
BENCHMARK(BM_Microphysics)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
