#include <worldgen/sim/model.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <future>
#include <limits>
#include <mutex>
#include <optional>
#include <ostream>
#include <stdexcept>

#include <worldgen/core/parallel.h>
#include <worldgen/sim/dynamics.h>

namespace wg::sim {

Model::Model(const ModelSetup& setup)
    : wind(setup.shape), moist(setup.shape), m_shape(setup.shape), m_lateral(setup.lateral), m_k(setup.constants), m_rain(setup.rain),
      m_physics_step(setup.physics_time_step) {
  m_solid = setup.solid.solid.empty() ? SolidMask(setup.shape) : setup.solid;
  m_base = hydrostatic_base(m_shape, setup.theta_bar, setup.surface_pressure, m_k, m_theta_row);
  for (int j = 0; j < m_shape.ny; ++j)
    for (int k = 0; k < m_shape.nz; ++k)
      for (int i = 0; i < m_shape.nx; ++i) moist.theta.at(i, j, k) = m_theta_row[size_t(j)];
  for (int t = 0; t < setup.tracers; ++t) tracers.emplace_back(m_shape);
  precipitation.assign(size_t(m_shape.nx) * size_t(m_shape.nz), 0.0);
  // the divergence a solve leaves is projected again by the next step's, not accumulated
  // (docs/decisions.md 46)
  m_projection = std::make_unique<PressureProjection>(m_shape, m_solid, m_lateral, m_base, 1e-10, setup.pressure_tolerance);
  m_domain.base = &m_base;
  m_domain.solid = &m_solid;
  m_domain.x = m_domain.z = m_lateral;
  m_geometry.emplace(m_shape, m_domain);
  m_transport = std::make_unique<AdvectStep>(*m_geometry, 2);
}

Model::~Model() = default;

double Model::water_aloft() const { return total_water(moist, m_solid, m_base); }

double Model::water_drift() const {
  CompensatedSum budget;
  for (double p : precipitation) budget.add(p);
  budget.add(water_aloft());
  budget.add(-m_water_in.sum);
  budget.add(-m_water_in.c);
  budget.add(-m_water_start);
  return std::fabs(budget.value()) / std::max(m_water_start, 1e-300);
}

double Model::static_energy() const {
  const GridShape& s = m_shape;
  double e = 0.0;
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j) {
      const double y = (j + 0.5) * s.dx, pi = m_base.exner_cell[size_t(j)], m = m_base.rho_cell[size_t(j)] * s.cell_volume();
      for (int i = 0; i < s.nx; ++i) {
        if (m_solid.at(i, j, k)) continue;
        const size_t c = s.index(i, j, k);
        e += (m_k.cp * moist.theta.v[c] * pi + m_k.Lv * moist.qv.v[c] + m_k.g * y) * m;
      }
    }
  return e;
}

namespace {

constexpr uint64_t kStateMagic = 0x32454154534d4957ull;  // "WIMSTAE2": the solver's last two potentials


struct Reader {
  const std::string& in;
  size_t at = 0;
  void get(void* p, size_t n) {
    if (n > in.size() - at) throw std::invalid_argument("model state: truncated");
    if (n > 0) std::memcpy(p, in.data() + at, n);  // an empty vector's data() may be null
    at += n;
  }
  void get_vector(std::vector<double>& v, bool exact = true) {
    uint64_t n = 0;
    get(&n, sizeof n);
    if (exact && n != v.size()) throw std::invalid_argument("model state: a field does not fit this grid");
    if (n > (in.size() - at) / sizeof(double)) throw std::invalid_argument("model state: truncated");
    v.resize(n);
    get(v.data(), n * sizeof(double));
  }
};

}  // namespace

std::string Model::save() const {
  std::string out;
  save_to(out);
  return out;
}

// the state's bytes in order, to `put(pointer, bytes)`
template <typename Put>
void Model::write_state_bytes(Put&& put) const {
  const auto put_vector = [&](const std::vector<double>& v) {
    const uint64_t n = v.size();
    put(&n, sizeof n);
    put(v.data(), n * sizeof(double));
  };
  put(&kStateMagic, sizeof kStateMagic);
  const int64_t dims[4] = {m_shape.nx, m_shape.ny, m_shape.nz, int64_t(tracers.size())};
  put(dims, sizeof dims);
  for (const auto* f : {&wind.u, &wind.v, &wind.w}) put_vector(*f);
  for (const auto* f : {&moist.theta, &moist.qv, &moist.qc, &moist.qr}) put_vector(f->v);
  for (const auto& t : tracers) put_vector(t.v);
  put_vector(precipitation);
  put(&m_water_in.sum, sizeof m_water_in.sum);
  put(&m_water_in.c, sizeof m_water_in.c);
  put_vector(m_projection->potential());
  put_vector(m_projection->previous_potential());
}

void Model::save_to(std::string& out) const {
  // the state is tens of megabytes at 250 m cells: counted first, so that it is copied once
  size_t bytes = 0;
  write_state_bytes([&](const void*, size_t n) { bytes += n; });
  out.reserve(out.size() + bytes);
  write_state_bytes([&](const void* p, size_t n) { out.append(static_cast<const char*>(p), n); });
}

void Model::save_to(std::ostream& out) const {
  write_state_bytes([&](const void* p, size_t n) { out.write(static_cast<const char*>(p), std::streamsize(n)); });
}

void Model::restore(const std::string& bytes) {
  Reader r{bytes};
  uint64_t magic = 0;
  r.get(&magic, sizeof magic);
  if (magic != kStateMagic) throw std::invalid_argument("model state: not a weather model state");
  int64_t dims[4];
  r.get(dims, sizeof dims);
  if (dims[0] != m_shape.nx || dims[1] != m_shape.ny || dims[2] != m_shape.nz || dims[3] != int64_t(tracers.size()))
    throw std::invalid_argument("model state: made for another grid");
  for (auto* f : {&wind.u, &wind.v, &wind.w}) r.get_vector(*f);
  for (auto* f : {&moist.theta, &moist.qv, &moist.qc, &moist.qr}) r.get_vector(f->v);
  for (auto& t : tracers) r.get_vector(t.v);
  r.get_vector(precipitation);
  r.get(&m_water_in.sum, sizeof m_water_in.sum);
  r.get(&m_water_in.c, sizeof m_water_in.c);
  std::vector<double> psi, previous;
  r.get_vector(psi, false);
  r.get_vector(previous, false);
  m_projection->set_potential(psi, previous);
  if (r.at != bytes.size()) throw std::invalid_argument("model state: trailing bytes");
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
  m_water_in = {};
  m_wind0 = wind;  // the inflow of open sides: the masses' own wind
  // the scalars' first step moves them with this wind: divergence-free from the start. Its ψ
  // is no warm start for the steps' (theirs are pressure × Δt), so the solver forgets it.
  m_projection->project(wind);
  m_projection->set_potential({}, {});
}

namespace {

// Open sides: where the initial wind blew inward the face keeps it (the masses' inflow);
// elsewhere the air leaves at the speed of the face inside it (zero gradient), never inward.
void set_open_faces(FaceVelocity& u, const FaceVelocity& u0) {
  const GridShape& s = u.shape;
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j) {
      const size_t a = u.iu(0, j, k), b = u.iu(s.nx, j, k);
      u.u[a] = u0.u[a] > 0 ? u0.u[a] : std::min(u.u[u.iu(1, j, k)], 0.0);
      u.u[b] = u0.u[b] < 0 ? u0.u[b] : std::max(u.u[u.iu(s.nx - 1, j, k)], 0.0);
    }
  for (int j = 0; j < s.ny; ++j)
    for (int i = 0; i < s.nx; ++i) {
      const size_t a = u.iw(i, j, 0), b = u.iw(i, j, s.nz);
      u.w[a] = u0.w[a] > 0 ? u0.w[a] : std::min(u.w[u.iw(i, j, 1)], 0.0);
      u.w[b] = u0.w[b] < 0 ? u0.w[b] : std::max(u.w[u.iw(i, j, s.nz - 1)], 0.0);
    }
}

}  // namespace

StepStats Model::step(double dt) {
  using Clock = std::chrono::steady_clock;
  const auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  StepStats st;
  auto t0 = Clock::now();
  advect_velocity(wind, m_wind_before, m_lateral, dt);
  std::swap(wind, m_wind_before);
  const FaceVelocity& u_n = m_wind_before;  // the scalars' wind: the step's starting one
  add_buoyancy(wind, moist, m_solid, m_theta_v_bar, dt, m_k, &u_n, &m_base);  // on the air uⁿ displaces, moist: forward–backward (decisions 67, 69)
  if (m_lateral == Lateral::Open) set_open_faces(wind, m_wind0);
  st.seconds_wind = since(t0);
  // from here the wind and the scalars touch disjoint state. The scalars: one SSP-RK(s, 2)
  // step in uⁿ with as many stages as keep each within the positivity bound, its mass fluxes
  // made once; then the moist physics. All of it is one queue of items, taken in order by the
  // threads beside the projection and, once it is done, by the projection's thread too
  // (decision 74): θ, q_v, q_c, q_r and the tracers one field an item, then the physics by
  // slabs of layers — their phase changes once the four water and heat fields have moved,
  // their rain's fall once every layer's phase changes are done. Whichever thread takes an
  // item, its bytes are the same.
  std::vector<ScalarField*> fields = {&moist.theta, &moist.qv, &moist.qc, &moist.qr};
  for (auto& t : tracers) fields.push_back(&t);
  std::vector<AdvectField> af;
  for (size_t f = 0; f < fields.size(); ++f) {
    const std::vector<double>* prof = &m_inflow[f];
    const int ny = m_shape.ny;
    af.push_back({fields[f], [prof, ny](Side side, int j) { return (*prof)[size_t(int(side) * ny + j)]; }});
  }
  double seconds[2][2] = {};  // per slot (0: beside the projection, 1: its thread): transport, physics
  const auto prepare = [&] {
    const auto t = Clock::now();
    st.courant = max_courant(u_n, *m_geometry, dt);
    st.advect_stages = ssp_stages(st.courant);
    m_transport->set(u_n, dt, st.advect_stages);
    seconds[0][0] += since(t);
  };
  MicrophysicsStep physics(moist, m_solid, m_base, dt, precipitation, m_k, m_rain, m_physics_step);
  const int nz = physics.layers_count(), slab = std::max(1, (nz + 15) / 16);
  const size_t n_fields = af.size(), n_slabs = size_t((nz + slab - 1) / slab), n_items = n_fields + 2 * n_slabs;
  std::vector<double> in(n_fields, 0.0);
  std::atomic<size_t> next{0};
  std::atomic<int> water_left{4};
  std::atomic<size_t> phase_left{n_slabs};
  std::mutex mutex;
  std::condition_variable changed;
  bool water_moved = false, rain_ready = false, stopped = false;  // under `mutex`
  const auto raise = [&](bool& flag) {
    {
      const std::lock_guard lock(mutex);
      flag = true;
    }
    changed.notify_all();
  };
  // waits for what an item needs, which the items before it (all taken, and finished by the
  // threads holding them) make; false where another thread failed
  const auto await = [&](const bool& flag) {
    std::unique_lock lock(mutex);
    changed.wait(lock, [&] { return flag || stopped; });
    return !stopped;
  };
  const auto work = [&](int slot) {
    try {
      for (size_t item = next++; item < n_items; item = next++) {
        if (item < n_fields) {
          const auto t = Clock::now();
          in[item] = m_transport->run(af[item], slot);
          seconds[slot][0] += since(t);
          if (item < 4 && --water_left == 0) raise(water_moved);
          continue;
        }
        const bool phase = item < n_fields + n_slabs;
        if (!await(phase ? water_moved : rain_ready)) return;
        const auto t = Clock::now();
        const int k0 = int(phase ? item - n_fields : item - n_fields - n_slabs) * slab, k1 = std::min(nz, k0 + slab);
        parallel_for(size_t(k1 - k0), 1, [&](size_t l0, size_t l1) {
          for (size_t l = l0; l < l1; ++l) phase ? physics.phase_changes(k0 + int(l)) : physics.sediment(k0 + int(l));
        });
        if (phase && --phase_left == 0) {
          physics.begin_sedimentation();
          raise(rain_ready);
        }
        seconds[slot][1] += since(t);
      }
    } catch (...) {
      next = n_items;  // no item starts after this
      raise(stopped);
      throw;
    }
  };
  // the projection (one thread: HYPRE's) and the queue beside it on the other threads, so
  // that the two never ask for more cores than the run has; the projection's thread waits for
  // the transport's fluxes (made beside it) before it takes items
  std::promise<void> prepared;
  std::future<void> ready = prepared.get_future();
  std::future<void> beside;
  if (const int threads = wg::thread_count(); threads >= 2)
    beside = std::async(std::launch::async, [&, threads] {
      wg::with_thread_limit(threads - 1, [&] {
        try {
          prepare();
        } catch (...) {
          prepared.set_exception(std::current_exception());
          throw;
        }
        prepared.set_value();
        work(0);
      });
    });
  t0 = Clock::now();
  ProjectionStats ps;
  try {
    ps = m_projection->project(wind);
  } catch (...) {
    next = n_items;  // no item starts after this
    if (beside.valid()) beside.wait();
    throw;
  }
  st.seconds_projection = since(t0);
  if (beside.valid()) {
    try {
      ready.get();
      wg::with_thread_limit(1, [&] { work(1); });  // the items not taken yet
    } catch (...) {
      next = n_items;
      beside.wait();  // its thread holds references to this frame
      throw;
    }
    beside.get();
  } else {
    prepare();
    work(0);
  }
  for (int f = 1; f <= 3; ++f) m_water_in.add(in[size_t(f)]);
  st.micro = physics.finish();
  st.seconds_transport = seconds[0][0] + seconds[1][0];
  st.seconds_physics = seconds[0][1] + seconds[1][1];
  st.sediment_substeps = st.micro.sediment_substeps;
  st.projection_iterations = ps.iterations;
  st.projection_converged = ps.converged;
  st.max_divergence = ps.max_divergence;
  // a NaN anywhere makes max_wind NaN (std::max would pass over it), so that the caller's
  // stability check sees it before the next step samples the wind there
  // (in chunks on every thread: a maximum is the same in any order)
  constexpr size_t kChunks = 64;
  double chunk_max[3][kChunks] = {};
  bool chunk_nan[3][kChunks] = {};
  const std::vector<double>* arrays[3] = {&wind.u, &wind.v, &wind.w};
  parallel_for(3 * kChunks, 1, [&](size_t c0, size_t c1) {
    for (size_t c = c0; c < c1; ++c) {
      const std::vector<double>& a = *arrays[c / kChunks];
      const size_t part = c % kChunks, lo = a.size() * part / kChunks, hi = a.size() * (part + 1) / kChunks;
      double m = 0.0;
      bool nan = false;
      for (size_t i = lo; i < hi; ++i) {
        m = std::max(m, std::fabs(a[i]));
        nan |= a[i] != a[i];
      }
      chunk_max[c / kChunks][part] = m;
      chunk_nan[c / kChunks][part] = nan;
    }
  });
  bool finite = true;
  for (int a = 0; a < 3; ++a)
    for (size_t part = 0; part < kChunks; ++part) {
      st.max_wind = std::max(st.max_wind, chunk_max[a][part]);
      finite = finite && !chunk_nan[a][part];
    }
  if (!finite) st.max_wind = std::numeric_limits<double>::quiet_NaN();
  return st;
}

}  // namespace wg::sim
