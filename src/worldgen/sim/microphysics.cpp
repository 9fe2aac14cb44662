#include <worldgen/sim/microphysics.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <worldgen/core/parallel.h>

namespace wg::sim {

namespace {
constexpr int kClearBlock = 16;  // cells of a row that share one bound of q_vs (see below)
}  // namespace

double total_water(const MoistState& s, const SolidMask& solid, const BaseState& base) {
  const GridShape& g = s.qv.shape;
  CompensatedSum sum;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        if (solid.at(i, j, k)) continue;
        const size_t c = g.index(i, j, k);
        const double rho = base.rho_cell[size_t(j)];
        sum.add(rho * s.qv.v[c]);
        sum.add(rho * s.qc.v[c]);
        sum.add(rho * s.qr.v[c]);
      }
  return sum.value() * g.cell_volume();
}

MicrophysicsStep::MicrophysicsStep(MoistState& state, const SolidMask& mask, const BaseState& base_state, double step,
                                   std::vector<double>& collected, const Constants& k, bool with_rain, double phase_step)
    : s(state), solid(mask), base(base_state), precipitation(collected), kc(k), dt(step), rain(with_rain) {
  if (!(phase_step >= 0.0) || (phase_step > 0.0 && dt / phase_step > 1e6))
    throw std::invalid_argument("microphysics_step: phase_step must be 0 or at least dt / 1e6");
  n_phase = phase_step > 0.0 && dt > phase_step ? int(std::ceil(dt / phase_step - 1e-9)) : 1;
  layers.resize(size_t(s.qv.shape.nz));
}

// --- phase changes, cell by cell, then the layer's fastest rain ---
void MicrophysicsStep::phase_changes(int k) {
  const GridShape& g = s.qv.shape;
  const double V = g.cell_volume(), lc = kc.Lv / kc.cp, hp = dt / n_phase;
  Layer& L = layers[size_t(k)];
  for (int j = 0; j < g.ny; ++j) {
    const double rho = base.rho_cell[size_t(j)], p = base.p_cell[size_t(j)], pi = base.exner_cell[size_t(j)];
    // Clear air well below saturation (most of the box) is left as it is: where a block of
    // the row's cells has q_v below q_vs at its coldest fluid cell (q_vs increases with T,
    // and the margin 1e-9 is far above its rounding), each clear cell there would find
    // itself unsaturated, so the exponential per cell is not needed. The cell is written
    // as the full path writes it (θ through T, q_v + q_c, q_c = 0), bit for bit.
    double qvs_floor = -1.0;
    for (int i = 0; i < g.nx; ++i) {
      if (i % kClearBlock == 0) {
        double t_min = std::numeric_limits<double>::infinity();
        for (int b = i; b < std::min(g.nx, i + kClearBlock); ++b)
          if (!solid.at(b, j, k)) t_min = std::min(t_min, s.theta.v[g.index(b, j, k)] * pi);
        qvs_floor = t_min >= 150.0 && t_min < 400.0 ? saturation_mixing_ratio(t_min, p) * (1.0 - 1e-9) : -1.0;
      }
      if (solid.at(i, j, k)) continue;
      const size_t c = g.index(i, j, k);
      double qv = s.qv.v[c], qc = s.qc.v[c], qr = s.qr.v[c];
      double T = s.theta.v[c] * pi;
      if (qc == 0.0 && qr == 0.0 && qv < qvs_floor) {
        s.qv.v[c] = qv + qc;
        s.qc.v[c] = 0.0;
        s.theta.v[c] = T / pi;
        continue;
      }
      double qvs_T = -1.0;  // q_vs(T, p) where the last process left it known, else < 0
      // the cell's processes in n equal sub-steps of hp (decision 68): rain grows by
      // accreting cloud and evaporates as it goes, so one long step of either (each
      // linearised in q_r) would under-state both. A sub-step that starts and ends with no
      // cloud and no rain leaves the cell as it is, so the loop stops there.
      for (int sub = 0; sub < n_phase; ++sub) {
        // autoconversion and accretion, implicit in q_r (DCMIP):
        // q_c' = (q_c − hp·0.001·max(q_c − 0.001, 0)) / (1 + hp·2.2·q_r^0.875)
        if (rain && (qc > 0.001 || (qc > 0.0 && qr > 0.0))) {
          const double qc_new = (qc - hp * std::max(0.001 * (qc - 0.001), 0.0)) / (1.0 + hp * 2.2 * (qr > 0.0 ? std::pow(qr, 0.875) : 0.0));  // pow(0, ·) = 0
          const double prod = std::clamp(qc - qc_new, 0.0, qc);
          qc -= prod;
          qr += prod;
          L.rain_formed += rho * prod * V;
        }
        // rain evaporation: at most the rain there is and what saturates the air (linearised)
        if (qr > 0.0) {
          const double qvs = qvs_T >= 0.0 ? qvs_T : saturation_mixing_ratio(T, p);
          qvs_T = qvs;
          if (qv < qvs) {
            qvs_T = -1.0;  // T changes
            const double d = T - 36.0, dqs = qvs * 17.27 * 237.0 / (d * d);
            const double to_saturate = (qvs - qv) / (1.0 + lc * dqs);
            const double ern = std::min({hp * rain_evaporation_rate(rho, qr, qv, qvs, p), qr, to_saturate});
            qr -= ern;
            qv += ern;
            T -= lc * ern;
            L.evaporated += rho * ern * V;
          }
        }
        // cloud: saturation adjustment to convergence
        const double qv_before = qv;
        const Adjusted a = saturation_adjustment(T, qv, qc, p, kc, qvs_T);
        qvs_T = a.qvs;
        T = a.T;
        qv = a.qv;
        qc = a.qc;
        L.condensed += rho * (qv_before - qv) * V;
        if (qc == 0.0 && qr == 0.0) break;
      }
      s.qv.v[c] = qv;
      s.qc.v[c] = qc;
      s.qr.v[c] = qr;
      s.theta.v[c] = T / pi;
    }
  }
  const double rho_s = base.rho_cell[0];
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const size_t c = g.index(i, j, k);
      if (!solid.at(i, j, k)) L.vmax = std::max(L.vmax, rain_terminal_velocity(base.rho_cell[size_t(j)], s.qr.v[c], rho_s));
    }
}

void MicrophysicsStep::begin_sedimentation() {
  vmax = 0.0;
  for (const Layer& L : layers) vmax = std::max(vmax, L.vmax);
  n = std::max(1, int(std::ceil(vmax * dt / (0.8 * s.qv.shape.dx))));
}

// --- sedimentation of rain, per column, flux form, sub-cycled ---
void MicrophysicsStep::sediment(int k) {
  if (!(vmax > 0.0)) return;
  const GridShape& g = s.qv.shape;
  const double V = g.cell_volume(), rho_s = base.rho_cell[0];
  const double h = dt / n, area = g.dx * g.dx;
  std::vector<double> flux(size_t(g.ny));  // kg leaving each cell of a column downward
  for (int sub = 0; sub < n; ++sub)  // columns are independent: each sub-cycles on its own
    for (int i = 0; i < g.nx; ++i) {
      for (int j = 0; j < g.ny; ++j) {
        const size_t c = g.index(i, j, k);
        flux[size_t(j)] = 0.0;
        if (solid.at(i, j, k) || s.qr.v[c] <= 0.0) continue;
        const double rho = base.rho_cell[size_t(j)];
        const double mass = rho * s.qr.v[c] * V;
        // upwind: the cell's rain through its bottom face, at most all of it
        flux[size_t(j)] = std::min(mass, rho * s.qr.v[c] * rain_terminal_velocity(rho, s.qr.v[c], rho_s) * area * h);
      }
      for (int j = 0; j < g.ny; ++j) {
        const double f = flux[size_t(j)];
        if (f <= 0.0) continue;
        const size_t c = g.index(i, j, k);
        s.qr.v[c] -= f / (base.rho_cell[size_t(j)] * V);
        if (s.qr.v[c] < 0.0) s.qr.v[c] = 0.0;  // round-off of "all of it"
        if (j == 0 || solid.at(i, j - 1, k)) {
          precipitation[size_t(k) * size_t(g.nx) + size_t(i)] += f;  // the ground or a solid face
          layers[size_t(k)].precipitated += f;
        } else {
          s.qr.v[g.index(i, j - 1, k)] += f / (base.rho_cell[size_t(j - 1)] * V);
        }
      }
    }
}

MicrophysicsStats MicrophysicsStep::finish() const {
  MicrophysicsStats st;
  st.phase_substeps = n_phase;
  st.sediment_substeps = n;
  for (const Layer& L : layers) {
    st.condensed += L.condensed;
    st.rain_formed += L.rain_formed;
    st.evaporated += L.evaporated;
    st.precipitated += L.precipitated;
  }
  return st;
}

MicrophysicsStats microphysics_step(MoistState& s, const SolidMask& solid, const BaseState& base, double dt,
                                    std::vector<double>& precipitation, const Constants& k, bool rain, double phase_step) {
  MicrophysicsStep m(s, solid, base, dt, precipitation, k, rain, phase_step);
  parallel_for(size_t(m.layers_count()), 1, [&](size_t k0, size_t k1) {
    for (size_t l = k0; l < k1; ++l) m.phase_changes(int(l));
  });
  m.begin_sedimentation();
  parallel_for(size_t(m.layers_count()), 1, [&](size_t k0, size_t k1) {
    for (size_t l = k0; l < k1; ++l) m.sediment(int(l));
  });
  return m.finish();
}

}  // namespace wg::sim
