#include <worldgen/sim/model.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include <worldgen/sim/dynamics.h>

namespace wg::sim {

Model::Model(const ModelSetup& setup)
    : wind(setup.shape), moist(setup.shape), m_shape(setup.shape), m_lateral(setup.lateral), m_k(setup.constants), m_rain(setup.rain) {
  m_solid = setup.solid.solid.empty() ? SolidMask(setup.shape) : setup.solid;
  m_base = hydrostatic_base(m_shape, setup.theta_bar, setup.surface_pressure, m_k, m_theta_row);
  for (int j = 0; j < m_shape.ny; ++j)
    for (int k = 0; k < m_shape.nz; ++k)
      for (int i = 0; i < m_shape.nx; ++i) moist.theta.at(i, j, k) = m_theta_row[size_t(j)];
  for (int t = 0; t < setup.tracers; ++t) tracers.emplace_back(m_shape);
  precipitation.assign(size_t(m_shape.nx) * size_t(m_shape.nz), 0.0);
  m_projection = std::make_unique<PressureProjection>(m_shape, m_solid, m_lateral, m_base);
  m_domain.base = &m_base;
  m_domain.solid = &m_solid;
  m_domain.x = m_domain.z = m_lateral;
}

Model::~Model() = default;

double Model::water_aloft() const { return total_water(moist, m_solid, m_base); }

double Model::water_drift() const {
  double collected = 0.0;
  for (double p : precipitation) collected += p;
  return std::fabs(water_aloft() + collected - m_water_in - m_water_start) / std::max(m_water_start, 1e-300);
}

void Model::start() {
  const GridShape& s = m_shape;
  m_theta_v_bar.assign(size_t(s.ny), 0.0);
  for (int j = 0; j < s.ny; ++j) {
    double sum = 0.0;
    int n = 0;
    for (int k = 0; k < s.nz; ++k)
      for (int i = 0; i < s.nx; ++i) {
        if (m_solid.at(i, j, k)) continue;
        const size_t c = s.index(i, j, k);
        sum += moist.theta.v[c] * (1.0 + 0.61 * moist.qv.v[c]);
        ++n;
      }
    m_theta_v_bar[size_t(j)] = n > 0 ? sum / n : m_theta_row[size_t(j)];
  }
  // the open sides bring in the air that was there at the start: per field, side and row,
  // the mean of that side's fluid cells
  std::vector<ScalarField*> fields = {&moist.theta, &moist.qv, &moist.qc, &moist.qr};
  for (auto& t : tracers) fields.push_back(&t);
  m_inflow.assign(fields.size(), std::vector<double>(size_t(4 * s.ny), 0.0));
  for (size_t f = 0; f < fields.size(); ++f)
    for (int side = 0; side < 4; ++side)
      for (int j = 0; j < s.ny; ++j) {
        double sum = 0.0;
        int n = 0;
        const int len = side < 2 ? s.nz : s.nx;
        for (int a = 0; a < len; ++a) {
          const int i = side == 0 ? 0 : side == 1 ? s.nx - 1 : a;
          const int k = side == 2 ? 0 : side == 3 ? s.nz - 1 : a;
          if (m_solid.at(i, j, k)) continue;
          sum += fields[f]->at(i, j, k);
          ++n;
        }
        m_inflow[f][size_t(side * s.ny + j)] = n > 0 ? sum / n : 0.0;
      }
  m_water_start = water_aloft();
  m_water_in = 0.0;
}

StepStats Model::step(double dt) {
  using Clock = std::chrono::steady_clock;
  const auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  StepStats st;
  auto t0 = Clock::now();
  advect_velocity(wind, m_lateral, dt);
  add_buoyancy(wind, moist, m_solid, m_theta_v_bar, dt, m_k);
  st.seconds_wind = since(t0);
  t0 = Clock::now();
  const ProjectionStats ps = m_projection->project(wind);
  st.seconds_projection = since(t0);
  t0 = Clock::now();
  st.projection_iterations = ps.iterations;
  st.max_divergence = ps.max_divergence;
  for (auto* f : {&wind.u, &wind.v, &wind.w})
    for (double x : *f) st.max_wind = std::max(st.max_wind, std::fabs(x));
  // the scalars, sub-stepped to the transport's Courant limit
  std::vector<ScalarField*> fields = {&moist.theta, &moist.qv, &moist.qc, &moist.qr};
  for (auto& t : tracers) fields.push_back(&t);
  std::vector<AdvectField> af;
  for (size_t f = 0; f < fields.size(); ++f) {
    const std::vector<double>* prof = &m_inflow[f];
    const int ny = m_shape.ny;
    af.push_back({fields[f], [prof, ny](Side side, int j) { return (*prof)[size_t(int(side) * ny + j)]; }});
  }
  const int n = advect_substeps(wind, m_domain, dt);
  st.advect_substeps = n;
  st.courant = max_courant(wind, m_domain, dt / n);
  for (int sub = 0; sub < n; ++sub) {
    const std::vector<double> in = advect(af, wind, m_domain, dt / n);
    m_water_in += in[1] + in[2] + in[3];
  }
  st.seconds_transport = since(t0);
  t0 = Clock::now();
  st.micro = microphysics_step(moist, m_solid, m_base, dt, precipitation, m_k, m_rain);
  st.seconds_physics = since(t0);
  st.sediment_substeps = st.micro.sediment_substeps;
  return st;
}

}  // namespace wg::sim
