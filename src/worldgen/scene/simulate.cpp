// `worldgen simulate` (SPEC.md §7a; docs/decisions.md 47–50): scene → initial state →
// frames, resumable.
#include <worldgen/scene/simulate.h>
#include <worldgen/scene/georeference.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>

#include <fmt/format.h>

#include <worldgen/core/atomic_file.h>
#include <worldgen/core/error.h>
#include <worldgen/core/json.h>
#include <worldgen/core/parallel.h>
#include <worldgen/core/rng.h>
#include <worldgen/io/heightmap_io.h>
#include <worldgen/io/image_io.h>
#include <worldgen/io/mesh_io.h>
#include <worldgen/io/vdb_io.h>
#include <worldgen/scene/build.h>
#include <worldgen/scene/render_job.h>
#include <worldgen/scene/scene_parse.h>
#include <worldgen/sim/model.h>
#include <worldgen/sim/rain_particles.h>

namespace wg::scene {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
constexpr double kMiB = 1024.0 * 1024.0;
constexpr uint64_t kStateMagic = 0x31454154534d4757ull;  // "WGMSTAE1"

/// The background's temperature profile T(y) = T₀ − Γ y over the domain's floor and the
/// hydrostatic pressure that goes with it (closed form), giving θ̄(y) = T (p₀ / p)^κ.
struct Profile {
  double T0, gamma, ps;  // K, K/m, Pa
  const sim::Constants& k;
  double T(double y) const { return T0 - gamma * y; }
  double p(double y) const {
    if (std::fabs(gamma) < 1e-12) return ps * std::exp(-k.g * y / (k.Rd * T0));
    return ps * std::pow(T(y) / T0, k.g / (k.Rd * gamma));
  }
  double theta(double y) const { return T(y) * std::pow(k.p0 / p(y), k.kappa); }
};

struct Setup {
  sim::ModelSetup model;
  std::vector<const VolumeDesc*> masses;  // insertion order: the first one holding a cell owns it
  int solid_cells = 0;
  std::optional<io::Georeference> geo;    // the precipitation map's, where the terrain is a DEM
  std::unique_ptr<World> solids;          // the baked solid volumes: display rain stays out of them
};

std::string mass_names(const std::vector<const VolumeDesc*>& masses) {
  std::string s;
  for (const auto* m : masses) s += (s.empty() ? "" : ",") + m->name;
  return s;
}

sim::GridShape grid_shape(const SimulationDesc& d) {
  sim::GridShape s;
  const Vec3d ext = d.domain.extent();
  const auto cells = [&](double e) { return int(std::max(3.0, std::ceil(e / d.cell_size - 1e-9))); };
  s.nx = cells(ext.x), s.ny = cells(ext.y), s.nz = cells(ext.z);
  s.dx = d.cell_size;
  s.origin = d.domain.lo;
  return s;
}

// Bytes per cell of the model: 3 face velocities, θ and three waters, the tracers, the
// transport's scratch copies (×2), the pressure system (7 entries of value + index, the CG
// vectors) and the semi-Lagrangian copy of the wind.
uint64_t estimate_bytes(const sim::GridShape& s, size_t tracers) {
  const double fields = 3 + 4 + double(tracers);
  return uint64_t(double(s.cells()) * (8.0 * fields * 3.0 + 7.0 * 12.0 + 6.0 * 8.0 + 8.0 * 3.0 + 16.0));
}

// The scene without its air masses and cloud volumes: what can be solid.
Scene solid_scene(const Scene& scene) {
  Scene solids = scene;
  solids.volumes.clear();
  for (const auto& v : scene.volumes) {
    if (v.kind == "air_mass" || v.kind == "cloud_layer" || v.kind == "cumulus") continue;
    if (const auto* c = std::get_if<model::ConstantParams>(&v.params); c && !model::occupies(c->type)) continue;
    if (const auto* f = std::get_if<volume::VdbFieldParams>(&v.params); f && !model::occupies(f->type)) continue;
    solids.volumes.push_back(v);
  }
  return solids;
}

// The scene's solid voxels on the model's grid: a cell is solid where its centre lies in an
// occupying voxel (soil, rock, water, snow, vegetation) of a volume. Cloud volumes are not baked.
void add_obstacles(const Scene& scene, Setup& su, const Progress& progress) {
  const Scene solids = solid_scene(scene);
  if (solids.volumes.empty()) return;
  su.solids = std::make_unique<World>(bake_world(solids, progress));
  const World& world = *su.solids;
  sim::SolidMask& m = su.model.solid;
  const sim::GridShape& s = su.model.shape;
  m = sim::SolidMask(s);
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        const Vec3d c = s.centre(i, j, k);
        for (const auto& v : world.volumes)
          if (model::occupies(v->at(c).type)) {
            m.solid[s.index(i, j, k)] = 1;
            ++su.solid_cells;
            break;
          }
      }
  su.geo = terrain_georeference(world.instances, s.origin, s.dx);
}

Setup make_setup(const Scene& scene, const Progress& progress) {
  const SimulationDesc& d = scene.simulation;
  Setup su;
  sim::ModelSetup& ms = su.model;
  ms.shape = grid_shape(d);
  ms.lateral = d.lateral == "periodic" ? sim::Lateral::Periodic : sim::Lateral::Open;
  ms.surface_pressure = d.surface_pressure;
  ms.constants = d.constants;
  ms.rain = d.rain;
  ms.pressure_tolerance = d.pressure_tolerance;
  ms.physics_time_step = d.physics_time_step;
  for (const VolumeDesc* v : scene.insertion_order())
    if (v->kind == "air_mass") su.masses.push_back(v);
  ms.tracers = int(su.masses.size());
  // the model, and the display drops of a frame (RainDrop + its PLY row + the render's sphere)
  const uint64_t bytes = estimate_bytes(ms.shape, su.masses.size()) + uint64_t(d.max_rain_drops) * 160;
  const uint64_t budget = scene.world.memory_budget_mib * uint64_t(kMiB);
  if (bytes > budget)
    throw BudgetError(fmt::format("{}: simulation.cell_size: {} m gives {} × {} × {} cells, an estimated {:.0f} MiB for the weather "
                                  "model and its display rain (simulation.max_rain_drops = {}), above world.memory_budget_mib = {} MiB; "
                                  "use larger cells, fewer drops or raise the budget",
                                  scene.file.string(), d.cell_size, ms.shape.nx, ms.shape.ny, ms.shape.nz, double(bytes) / kMiB,
                                  d.max_rain_drops, scene.world.memory_budget_mib));
  const Profile bg{d.temperature, d.lapse_rate * 1e-3, d.surface_pressure, ms.constants};
  const double top = ms.shape.ny * ms.shape.dx;
  if (bg.T(top) < 100.0)
    throw KeyError(scene.file.string(), "simulation.lapse_rate", fmt::format("takes the background below 100 K at the top ({} m up)", top));
  ms.theta_bar = [bg](double y) { return bg.theta(y); };
  if (d.obstacles) add_obstacles(scene, su, progress);
  else if (const Scene solids = solid_scene(scene); !solids.volumes.empty()) su.geo = terrain_georeference(instantiate(solids), su.model.shape.origin, su.model.shape.dx);
  return su;
}

// The initial state: every fluid cell holds the air of the first mass (in insertion order)
// whose box contains its centre, or the background; winds on the faces are the mean of the
// two cells' winds.
void initial_state(const Scene& scene, const Setup& su, sim::Model& m) {
  const SimulationDesc& d = scene.simulation;
  const sim::GridShape& s = m.shape();
  const sim::BaseState& b = m.base();
  std::vector<Vec3d> wind(s.cells(), Vec3d(0.0));
  // the base state's π at height y above the floor: (p_s / p₀)^κ at 0, linear between the
  // cell rows' centres (a mass's floor need not be a cell centre)
  const sim::Constants& kc = d.constants;
  const auto exner_at = [&](double y) {
    const double ys = std::clamp(y / s.dx - 0.5, -0.5, double(s.ny) - 1.0);
    if (ys < 0.0) {
      const double pis = std::pow(d.surface_pressure / kc.p0, kc.kappa);
      return pis + (ys + 0.5) / 0.5 * (b.exner_cell[0] - pis);
    }
    const int j0 = std::min(int(ys), s.ny - 2);  // ny ≥ 3 (parse_simulation)
    const double f = ys - j0;
    return b.exner_cell[size_t(j0)] * (1.0 - f) + b.exner_cell[size_t(j0 + 1)] * f;
  };
  for (int kk = 0; kk < s.nz; ++kk)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        const size_t c = s.index(i, j, kk);
        if (m.solid().at(i, j, kk)) continue;
        const Vec3d p = s.centre(i, j, kk);
        const double pi = b.exner_cell[size_t(j)], pres = b.p_cell[size_t(j)];
        double T = m.moist.theta.v[c] * pi, rh = d.relative_humidity;
        Vec3d w = d.wind;
        for (size_t t = 0; t < su.masses.size(); ++t) {
          const VolumeDesc& v = *su.masses[t];
          if (!v.box.contains(p)) continue;
          const auto& a = std::get<AirMassDesc>(v.params);
          const double floor_y = v.box.lo.y;
          double T0 = d.temperature - d.lapse_rate * 1e-3 * (floor_y - s.origin.y);  // neither given: the background's
          if (a.temperature) T0 = *a.temperature;
          else if (a.potential_temperature) T0 = *a.potential_temperature * exner_at(floor_y - s.origin.y);
          T = T0 - a.lapse_rate * 1e-3 * (p.y - floor_y);
          const double f = std::clamp((p.y - floor_y) / v.box.extent().y, 0.0, 1.0);
          rh = a.relative_humidity + f * (a.relative_humidity_top - a.relative_humidity);
          w = a.wind;
          m.tracers[t].v[c] = 1.0;
          break;
        }
        if (T < 100.0) {
          std::string key = "simulation.lapse_rate";
          for (size_t t = 0; t < su.masses.size(); ++t)
            if (m.tracers[t].v[c] > 0) key = su.masses[t]->key + ".lapse_rate";
          throw KeyError(scene.file.string(), key, fmt::format("takes the air at y = {} m to {:.1f} K (below 100 K)", p.y, T));
        }
        m.moist.theta.v[c] = T / pi;
        m.moist.qv.v[c] = rh * sim::saturation_mixing_ratio(T, pres);
        wind[c] = w;
      }
  // faces: the mean of the two cells (one cell at the domain's sides); walls and solids are
  // closed by the first projection
  auto& u = m.wind;
  const auto cell_wind = [&](int i, int j, int kk) -> const Vec3d* {
    if (m.lateral() == sim::Lateral::Periodic) i = (i + s.nx) % s.nx, kk = (kk + s.nz) % s.nz;
    if (i < 0 || i >= s.nx || j < 0 || j >= s.ny || kk < 0 || kk >= s.nz || m.solid().at(i, j, kk)) return nullptr;
    return &wind[s.index(i, j, kk)];
  };
  const auto face = [&](const Vec3d* a, const Vec3d* c, int axis) {
    if (a && c) return 0.5 * ((*a)[axis] + (*c)[axis]);
    return a ? (*a)[axis] : c ? (*c)[axis] : 0.0;
  };
  for (int kk = 0; kk < s.nz; ++kk)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i <= s.nx; ++i) u.u[u.iu(i, j, kk)] = face(cell_wind(i - 1, j, kk), cell_wind(i, j, kk), 0);
  for (int kk = 0; kk < s.nz; ++kk)
    for (int j = 1; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) u.v[u.iv(i, j, kk)] = face(cell_wind(i, j - 1, kk), cell_wind(i, j, kk), 1);
  for (int kk = 0; kk <= s.nz; ++kk)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) u.w[u.iw(i, j, kk)] = face(cell_wind(i, j, kk - 1), cell_wind(i, j, kk), 2);
}

// ---- outputs ---------------------------------------------------------------------------

std::string frame_name(int frame, std::string_view ext, std::string_view prefix = "frame_") {
  return fmt::format("{}{:04d}.{}", prefix, frame, ext);
}

// Cloud water as a renderable density: with the default cloud material (σ_s = 0.05 /m per
// unit density) it gives the extinction of droplets of 10 µm effective radius,
// σ = 1.5 LWC / (ρ_w r_e) = 0.15 /m per g/m³ of cloud water (decisions.md 48).
constexpr double kDensityPerGramPerM3 = 3.0;

/// The frame's grids, made (in parallel: layers of cells, then grid by grid) and held for
/// writing.
io::DenseVdb frame_vdb(const sim::Model& m, const std::vector<const VolumeDesc*>& masses, int frame, double time, io::UpAxis up) {
  const sim::GridShape& s = m.shape();
  const sim::BaseState& b = m.base();
  const size_t n = s.cells();
  std::vector<float> density(n), qv(n), qc(n), qr(n), temp(n), vel(3 * n);
  std::vector<std::vector<float>> tr(masses.size(), std::vector<float>(n));
  parallel_for(size_t(s.nz), 1, [&](size_t k0, size_t k1) {
    for (int k = int(k0); k < int(k1); ++k)
      for (int j = 0; j < s.ny; ++j)
        for (int i = 0; i < s.nx; ++i) {
          const size_t c = s.index(i, j, k);
          if (m.solid().at(i, j, k)) continue;
          const double rho = b.rho_cell[size_t(j)];
          density[c] = float(kDensityPerGramPerM3 * 1000.0 * rho * m.moist.qc.v[c]);
          qv[c] = float(m.moist.qv.v[c]);
          qc[c] = float(m.moist.qc.v[c]);
          qr[c] = float(m.moist.qr.v[c]);
          temp[c] = float(m.moist.theta.v[c] * b.exner_cell[size_t(j)]);
          const auto& u = m.wind;
          // the wind in the file's frame (export.up_axis)
          const Vec3d wind = io::to_file_frame(Vec3d(0.5 * (u.u[u.iu(i, j, k)] + u.u[u.iu(i + 1, j, k)]), 0.5 * (u.v[u.iv(i, j, k)] + u.v[u.iv(i, j + 1, k)]),
                                                    0.5 * (u.w[u.iw(i, j, k)] + u.w[u.iw(i, j, k + 1)])),
                                              up);
          vel[3 * c + 0] = float(wind.x);
          vel[3 * c + 1] = float(wind.y);
          vel[3 * c + 2] = float(wind.z);
          for (size_t t = 0; t < masses.size(); ++t) tr[t][c] = float(m.tracers[t].v[c]);
        }
  });
  io::DenseLayout l{s.nx, s.ny, s.nz, s.dx, s.origin, up};
  std::vector<io::DenseGrid> g;
  g.push_back({"density", 1, density.data(), true, false, 0.0f,
               {{"worldgen:definition", "3 x cloud water in g/m^3: the default cloud material gives droplets of 10 um effective radius"}}});
  g.push_back({"q_v", 1, qv.data(), false, false, 0.0f, {{"worldgen:units", "kg/kg of dry air"}}});
  g.push_back({"q_c", 1, qc.data(), false, false, 0.0f, {{"worldgen:units", "kg/kg of dry air"}}});
  g.push_back({"q_r", 1, qr.data(), false, false, 0.0f, {{"worldgen:units", "kg/kg of dry air"}}});
  g.push_back({"temperature", 1, temp.data(), false, false, 0.0f, {{"worldgen:units", "K"}}});
  g.push_back({"velocity", 3, vel.data(), false, false, 0.0f,
               {{"worldgen:units", "m/s"}, {"worldgen:staggering", "cell-centred (the mean of the two face-normal velocities per axis)"}}});
  for (size_t t = 0; t < masses.size(); ++t)
    g.push_back({"tracer_" + masses[t]->name, 1, tr[t].data(), true, false, 0.0f, {{"worldgen:units", "mass fraction"}}});
  return io::DenseVdb(l, g,
                      {{"worldgen:kind", "simulation frame"}, {"worldgen:frame", std::to_string(frame)},
                       {"worldgen:time", fmt::format("{}", time)}, {"worldgen:air_masses", mass_names(masses)},
                       {"worldgen:version", "0.1.0"}});
}

std::vector<sim::RainDrop> frame_drops(const sim::Model& m, const SimulationDesc& d, const Setup& su, int frame) {
  if (d.max_rain_drops <= 0) return {};
  const sim::GridShape& s = m.shape();
  double rain_kg = 0.0;
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i)
        if (!m.solid().at(i, j, k)) rain_kg += m.base().rho_cell[size_t(j)] * s.cell_volume() * m.moist.qr.at(i, j, k);
  if (rain_kg <= 0) return {};
  const double per_kg = double(d.max_rain_drops) / rain_kg;
  auto drops = sim::rain_particles(m.moist, m.solid(), m.base(), &m.wind, m.lateral(), d.seed ^ (uint64_t(frame) * 0x9e3779b97f4a7c15ull), per_kg);
  if (su.solids) {
    // a fluid cell may reach below the terrain's surface (the grid's staircase): no drop there
    std::erase_if(drops, [&](const sim::RainDrop& r) {
      for (const auto& inst : su.solids->instances) {
        const Box3d box = inst.terrain ? inst.terrain->params().box : Box3d{};
        if (inst.terrain && box.contains(r.position) && r.position.y <= inst.terrain->height(r.position.x, r.position.z)) return true;
      }
      for (const auto& v : su.solids->volumes)
        if (model::occupies(v->at(r.position).type)) return true;
      return false;
    });
  }
  return drops;
}

void write_rain_ply(const fs::path& path, const std::vector<sim::RainDrop>& drops, io::UpAxis up) {
  io::PointCloud pc;
  pc.comment = fmt::format("worldgen display rain: metres, {} up; velocity m/s, diameter mm (Marshall-Palmer)", up == io::UpAxis::Z ? "z" : "y");
  pc.property_names = {"vx", "vy", "vz", "diameter"};
  for (const auto& r : drops) {
    const Vec3d p = io::to_file_frame(r.position, up), v = io::to_file_frame(r.velocity, up);
    pc.positions.insert(pc.positions.end(), {float(p.x), float(p.y), float(p.z)});
    pc.properties.insert(pc.properties.end(), {float(v.x), float(v.y), float(v.z), float(r.diameter_mm)});
  }
  io::write_points_ply(path, pc);
}

std::vector<float> precipitation_mm(const sim::Model& m) {
  const sim::GridShape& s = m.shape();
  std::vector<float> mm(m.precipitation.size());
  // kg over a dx² column: 1 kg/m² of water is 1 mm
  for (size_t n = 0; n < mm.size(); ++n) mm[n] = float(m.precipitation[n] / (s.dx * s.dx));
  return mm;
}

void write_precipitation(const fs::path& dir, const Scene& scene, const sim::Model& m, const Setup& su, int frame, double time) {
  const sim::GridShape& s = m.shape();
  const std::vector<float> mm = precipitation_mm(m);
  io::ImageMetadata meta;
  meta.datetime = scene_datetime(scene, time);
  meta.strings = {{"worldgen:units", "mm"}, {"worldgen:quantity", "accumulated precipitation"}, {"worldgen:frame", std::to_string(frame)}};
  io::write_image(dir / "precipitation.exr", s.nx, s.nz, 1, mm, meta);
  io::write_heightmap(dir / "precipitation.png", mm, s.nx, s.nz, "precipitation", "mm");  // 16-bit, its mm range in the metadata
  if (su.geo)
    io::write_geotiff(dir / "precipitation.tif", mm, s.nx, s.nz, *su.geo,
                      fmt::format("worldgen accumulated precipitation, mm, after frame {}", frame));
}

struct FrameLog {
  int frame = 0, steps = 0, iterations_max = 0;
  double time = 0, dt = 0, iterations_mean = 0, max_wind = 0, courant = 0, max_divergence = 0;
  int advect_stages = 0, sediment_substeps = 0, physics_substeps = 0, unconverged = 0;
  double condensed = 0, rain_formed = 0, evaporated = 0, precipitated = 0;
  size_t rain_drops = 0;
};

std::string frame_json(const FrameLog& f, const sim::Model& m) {
  const sim::GridShape& s = m.shape();
  sim::CompensatedSum collected_sum, cloud_sum, rain_sum, vapour_sum;
  for (double p : m.precipitation) collected_sum.add(p);
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        if (m.solid().at(i, j, k)) continue;
        const double mass = m.base().rho_cell[size_t(j)] * s.cell_volume();
        vapour_sum.add(mass * m.moist.qv.at(i, j, k));
        cloud_sum.add(mass * m.moist.qc.at(i, j, k));
        rain_sum.add(mass * m.moist.qr.at(i, j, k));
      }
  const double collected = collected_sum.value(), vapour = vapour_sum.value(), cloud = cloud_sum.value(), rain = rain_sum.value();
  return fmt::format(
      "{{\n  \"frame\": {},\n  \"time\": {},\n  \"steps\": {},\n  \"dt\": {},\n"
      "  \"water\": {{\"start_kg\": {:.17g}, \"vapour_kg\": {:.17g}, \"cloud_kg\": {:.17g}, \"rain_aloft_kg\": {:.17g}, "
      "\"collected_kg\": {:.17g}, \"net_inflow_kg\": {:.17g}, \"relative_drift\": {:.3e}}},\n"
      "  \"energy_J\": {:.17g},\n  \"max_wind\": {:.6g},\n  \"courant\": {:.4f},\n  \"max_divergence\": {:.3e},\n"
      "  \"solver_iterations\": {{\"max\": {}, \"mean\": {:.1f}, \"unconverged_steps\": {}}},\n  \"advect_stages\": {},\n  \"sediment_substeps\": {},\n  \"physics_substeps\": {},\n"
      "  \"frame_kg\": {{\"condensed\": {:.9g}, \"rain_formed\": {:.9g}, \"evaporated\": {:.9g}, \"precipitated\": {:.9g}}},\n"
      "  \"rain_drops\": {}\n}}\n",
      f.frame, f.time, f.steps, f.dt, m.water_start(), vapour, cloud, rain, collected, m.water_in(), m.water_drift(), m.static_energy(),
      f.max_wind, f.courant, f.max_divergence, f.iterations_max, f.iterations_mean, f.unconverged, f.advect_stages, f.sediment_substeps, f.physics_substeps,
      f.condensed,
      f.rain_formed, f.evaporated, f.precipitated, f.rain_drops);
}

// ---- the state file ----------------------------------------------------------------------

uint64_t run_key(const Scene& scene) {
  // the scene's text decides every setting, its input files (height maps, .vdb) the obstacles
  uint64_t h = hash_tag(scene.text, hash_tag("worldgen simulate state 1"));
  for (const auto& v : scene.volumes) {
    fs::path input;
    if (const auto* t = std::get_if<TerrainDesc>(&v.params)) input = t->heightmap;
    if (const auto* f = std::get_if<volume::VdbFieldParams>(&v.params)) input = f->file;
    if (input.empty()) continue;
    std::ifstream in(input, std::ios::binary);
    h = hash_tag(std::string((std::istreambuf_iterator<char>(in)), {}), h);
  }
  return h;
}

/// The state over `file`'s spare (tens of megabytes at 250 m cells, straight to it, in place:
/// decision 81); the caller commits it, with the size returned, once the frame's other files
/// are in place.
uint64_t write_state(const RecycledFile& file, uint64_t key, int frame, double time, const sim::Model& m) {
  std::fstream out = file.open_spare();
  const auto put = [&](const void* p, size_t n) { out.write(static_cast<const char*>(p), std::streamsize(n)); };
  put(&kStateMagic, sizeof kStateMagic);
  put(&key, sizeof key);
  const int64_t f = frame;
  put(&f, sizeof f);
  put(&time, sizeof time);
  m.save_to(out);
  const std::streamoff size = out.tellp();
  out.close();
  if (!out || size < 0) throw std::runtime_error(fmt::format("cannot write {}", file.target().string()));
  return uint64_t(size);
}

struct SavedState {
  int frame = 0;
  double time = 0;
};

std::optional<SavedState> read_state(const fs::path& path, uint64_t key, sim::Model& m) {
  if (!fs::exists(path)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  uint64_t magic = 0, k = 0;
  int64_t f = 0;
  double t = 0;
  const size_t head = sizeof magic + sizeof k + sizeof f + sizeof t;
  if (bytes.size() < head) throw InputError(fmt::format("{}: not a simulation state (truncated); remove it or pass --restart", path.string()));
  std::memcpy(&magic, bytes.data(), 8);
  std::memcpy(&k, bytes.data() + 8, 8);
  std::memcpy(&f, bytes.data() + 16, 8);
  std::memcpy(&t, bytes.data() + 24, 8);
  if (magic != kStateMagic) throw InputError(fmt::format("{}: not a simulation state; remove it or pass --restart", path.string()));
  if (f < 0 || f > 100'000'000 || !std::isfinite(t) || t < 0)
    throw InputError(fmt::format("{}: a corrupt simulation state (frame {}, time {}); remove it or pass --restart", path.string(), f, t));
  if (k != key)
    throw InputError(fmt::format("{}: the state of a run of another scene (or of this scene before it changed); pass --restart "
                                 "to start over, or use another --out",
                                 path.string()));
  try {
    m.restore(bytes.substr(head));
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("{}: {}; pass --restart to start over", path.string(), e.what()));
  }
  return SavedState{int(f), t};
}

// ---- rendering a frame ------------------------------------------------------------------

Scene frame_scene(const Scene& scene, const fs::path& vdb, const std::vector<sim::RainDrop>& drops, double cell) {
  Scene r = scene;
  r.volumes.clear();
  for (const auto& v : scene.volumes)
    if (v.kind != "air_mass") r.volumes.push_back(v);
  const auto material = [&](const std::string& name, const MaterialDesc& def) {
    for (size_t i = 0; i < r.materials.size(); ++i)
      if (r.materials[i].name == name) return int32_t(i);
    r.materials.push_back(def);
    return int32_t(r.materials.size() - 1);
  };
  VolumeDesc w;
  w.name = "weather";
  w.kind = "vdb";
  w.key = "simulation";
  w.box = scene.simulation.domain;
  w.voxel_size = cell / 2;  // trilinear between the model's cells
  w.order = r.volumes.size();
  volume::VdbFieldParams p;
  p.file = vdb;
  p.grid = "density";
  p.material = material("cloud", *builtin_material("cloud"));
  w.params = p;
  r.volumes.push_back(w);
  if (!drops.empty()) {
    MaterialDesc rain;
    rain.name = "rain";
    rain.color = Vec3d(0.75, 0.78, 0.82);
    rain.builtin = true;
    const int32_t mat = material("rain", rain);
    const double radius = scene.simulation.drop_radius > 0 ? scene.simulation.drop_radius : cell / 25.0;
    const size_t stride = std::max<size_t>(1, drops.size() / 20000);  // at most ~20 000 spheres
    for (size_t n = 0; n < drops.size(); n += stride) {
      ObjectDesc o;
      o.shape = "sphere";
      o.center = drops[n].position;
      o.radius = radius;
      o.material = mat;
      r.objects.push_back(o);
    }
  }
  return r;
}

// The drops a frame's render shows: their positions rounded to float, as the frame's
// rain_NNNN.ply holds them, so that a render from the files is this render byte for byte
std::vector<sim::RainDrop> shown_drops(const std::vector<sim::RainDrop>& drops) {
  std::vector<sim::RainDrop> r = drops;
  for (auto& d : r) d.position = Vec3d(Vec3f(d.position));
  return r;
}

}  // namespace

RenderReport render_simulation_frame(const Scene& scene, const fs::path& dir, int frame, RenderOptions ro) {
  const std::string file = scene.file.string();
  if (!scene.simulation.present) throw KeyError(file, "simulation", "the scene has no [simulation]: no frames to render");
  if (io::parse_up_axis(scene.exports.up_axis) != io::UpAxis::Y)
    throw KeyError(file, "export.up_axis", "frames written z up are rendered while they are simulated (`worldgen simulate --render`), "
                                           "not from their files");
  if (frame < 0 || frame > 999999) throw InputError(fmt::format("frame: must be in [0, 999999], got {}", frame));
  const fs::path vdb = dir / frame_name(frame, "vdb"), ply = dir / frame_name(frame, "ply", "rain_");
  if (!fs::is_regular_file(vdb))
    throw InputError(fmt::format("{}: no such file: frame {} of the simulation in {} (`worldgen simulate` writes it)", vdb.string(), frame,
                                 dir.string()));
  std::vector<sim::RainDrop> drops;
  if (fs::is_regular_file(ply))
    for (const auto& p : io::read_ply_points(ply)) drops.push_back({Vec3d(p), {}, 0.0});
  if (ro.image.empty()) ro.image = dir / frame_name(frame, "png");
  ro.checkpoint_seconds = 0.0;
  return render(frame_scene(scene, vdb, drops, scene.simulation.cell_size), ro);
}

std::string SimulateReport::to_json() const {
  const double minutes = simulated_seconds / 60.0;
  return fmt::format(
      "{{\n  \"scene\": \"{}\",\n  \"out\": \"{}\",\n  \"grid\": [{}, {}, {}],\n  \"cell_size\": {},\n  \"cells\": {},\n"
      "  \"solid_cells\": {},\n  \"resumed\": {},\n  \"first_frame\": {},\n  \"last_frame\": {},\n  \"steps\": {},\n"
      "  \"simulated_seconds\": {},\n  \"seconds\": {:.3f},\n  \"setup_seconds\": {:.3f},\n  \"step_seconds\": {:.3f},\n"
      "  \"output_seconds\": {:.3f},\n  \"render_seconds\": {:.3f},\n"
      "  \"phase_seconds\": {{\"wind\": {:.3f}, \"projection\": {:.3f}, \"transport\": {:.3f}, \"physics\": {:.3f}}},\n"
      "  \"seconds_per_simulated_minute\": {:.3f},\n  \"cell_updates_per_second\": {:.0f},\n  \"max_water_drift\": {:.3e}\n}}\n",
      json_escape(scene), json_escape(out_dir), nx, ny, nz, cell_size, uint64_t(nx) * ny * nz, solid_cells, resumed ? "true" : "false", first_frame, last_frame,
      steps, simulated_seconds, seconds, setup_seconds, step_seconds, output_seconds, render_seconds, seconds_wind, seconds_projection,
      seconds_transport, seconds_physics, minutes > 0 ? step_seconds / minutes : 0.0, cell_updates_per_second(), water_drift);
}

SimulateReport simulate(const Scene& scene, const SimulateOptions& opt) {
  const auto t_start = Clock::now();
  const std::string file = scene.file.string();
  if (!scene.simulation.present)
    throw KeyError(file, "simulation", "the scene has no [simulation] table (the weather model's domain, grid and clock)");
  const SimulationDesc& d = scene.simulation;
  if (opt.frames && *opt.frames < 0) throw InputError(fmt::format("--frames must be ≥ 0, got {}", *opt.frames));
  if (opt.duration && !(*opt.duration > 0)) throw InputError(fmt::format("--duration must be > 0 s, got {}", *opt.duration));
  const int frames = opt.frames ? *opt.frames : int(std::ceil((opt.duration ? *opt.duration : d.duration) / d.output_interval - 1e-9));
  if (opt.render && (!scene.camera.width || !scene.camera.height)) throw InputError("--render needs the scene's camera");

  const fs::path out = opt.out_dir;
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw InputError(fmt::format("{}: cannot create the output folder: {}", out.string(), ec.message()));

  SimulateReport rep;
  rep.scene = file;
  rep.out_dir = out.string();
  Setup su = make_setup(scene, opt.progress);
  sim::Model model(su.model);
  initial_state(scene, su, model);
  model.start();
  rep.nx = su.model.shape.nx, rep.ny = su.model.shape.ny, rep.nz = su.model.shape.nz;
  rep.cell_size = su.model.shape.dx;
  rep.solid_cells = su.solid_cells;

  const fs::path state_path = out / "simulation.state";
  const uint64_t key = run_key(scene);
  int frame = 0;
  double time = 0.0;
  if (!opt.restart) {
    if (auto saved = read_state(state_path, key, model)) {
      frame = saved->frame, time = saved->time;
      rep.resumed = true;
      if (opt.log) opt.log(fmt::format("resuming after frame {} (t = {} s) from {}", frame, time, state_path.string()));
    }
  }
  const auto log = [&](const std::string& s) {
    if (opt.log) opt.log(s);
  };
  log(fmt::format("weather model: {} × {} × {} cells of {} m ({} solid), {} air mass{}{}", rep.nx, rep.ny, rep.nz, rep.cell_size,
                  rep.solid_cells, su.masses.size(), su.masses.size() == 1 ? "" : "es",
                  su.masses.empty() ? "" : " (" + mass_names(su.masses) + ")"));
  rep.setup_seconds = since(t_start);
  RecycledFile state(state_path);
  const auto write_outputs = [&](FrameLog fl) {
    const auto t0 = Clock::now();
    const io::UpAxis up = io::parse_up_axis(scene.exports.up_axis);
    const io::DenseVdb vdb = frame_vdb(model, su.masses, fl.frame, fl.time, up);
    // OpenVDB writes a file on one thread: the frame's display rain, its other files and the
    // state (over the spare file) beside it. The state is committed last: a stop before that
    // redoes the frame.
    std::vector<sim::RainDrop> drops;
    uint64_t state_size = 0;
    parallel_tasks(2, size_t(thread_count()), [&](size_t task) {
      if (task == 0) {
        vdb.write(out / frame_name(fl.frame, "vdb"));
        return;
      }
      drops = frame_drops(model, d, su, fl.frame);
      fl.rain_drops = drops.size();
      write_rain_ply(out / frame_name(fl.frame, "ply", "rain_"), drops, up);
      write_precipitation(out, scene, model, su, fl.frame, fl.time);
      write_file_atomic(out / frame_name(fl.frame, "json"), frame_json(fl, model));
      state_size = write_state(state, key, fl.frame, fl.time, model);
    });
    rep.output_seconds += since(t0);
    if (opt.render && fl.frame % std::max(1, opt.render_every) == 0) {
      const auto t1 = Clock::now();
      RenderOptions ro;
      ro.image = out / frame_name(fl.frame, "png");
      ro.width = opt.width, ro.height = opt.height, ro.spp = opt.spp;
      ro.checkpoint_seconds = 0.0;
      ro.progress.cancelled = opt.progress.cancelled;
      // the render reads the frame in our frame (y up): a z-up export gets a y-up copy for it
      fs::path render_vdb = out / frame_name(fl.frame, "vdb");
      struct Remove {
        fs::path p;
        ~Remove() {
          std::error_code ec;
          if (!p.empty()) fs::remove(p, ec);
        }
      } render_copy;
      if (io::parse_up_axis(scene.exports.up_axis) != io::UpAxis::Y) {
        render_copy.p = render_vdb = out / (".render_" + frame_name(fl.frame, "vdb"));
        frame_vdb(model, su.masses, fl.frame, fl.time, io::UpAxis::Y).write(render_vdb);
      }
      const Scene fs_scene = frame_scene(scene, render_vdb, shown_drops(drops), rep.cell_size);
      const RenderReport rr = render(fs_scene, ro);
      if (rr.stats.interrupted) throw Cancelled();  // no state: a rerun redoes this frame, image included
      rep.render_seconds += since(t1);
    }
    const auto t2 = Clock::now();
    state.commit(state_size);
    rep.output_seconds += since(t2);
  };
  if (frame == 0 && !rep.resumed) {
    FrameLog fl;
    write_outputs(fl);
  }
  rep.first_frame = frame + 1;
  rep.last_frame = frame;
  const double cell = su.model.shape.dx;
  for (int f = frame + 1; f <= frames; ++f) {
    FrameLog fl;
    fl.frame = f;
    // the frame's time step: fixed, or from the Courant number of the wind at its start; the
    // steps divide the output interval exactly
    double dt = d.time_step.value_or(0.0);
    if (!d.time_step) {
      double umax = 0.0;
      for (const auto* v : {&model.wind.u, &model.wind.v, &model.wind.w})
        for (double x : *v) umax = std::max(umax, std::fabs(x));
      dt = std::min(d.max_time_step, d.cfl * cell / std::max(umax, 1e-6));
    }
    const int n = std::max(1, int(std::ceil(d.output_interval / dt - 1e-9)));
    dt = d.output_interval / n;
    fl.dt = dt;
    const auto t0 = Clock::now();
    double iters = 0;
    for (int step = 0; step < n; ++step) {
      if (opt.progress.should_stop()) throw Cancelled();
      const sim::StepStats st = model.step(dt);
      ++fl.steps;
      if (!st.projection_converged) ++fl.unconverged;
      iters += st.projection_iterations;
      fl.iterations_max = std::max(fl.iterations_max, st.projection_iterations);
      fl.max_wind = std::max(fl.max_wind, st.max_wind);
      fl.courant = std::max(fl.courant, st.courant);
      fl.max_divergence = std::max(fl.max_divergence, st.max_divergence);
      fl.advect_stages = std::max(fl.advect_stages, st.advect_stages);
      fl.sediment_substeps = std::max(fl.sediment_substeps, st.sediment_substeps);
      fl.physics_substeps = std::max(fl.physics_substeps, st.micro.phase_substeps);
      fl.condensed += st.micro.condensed, fl.rain_formed += st.micro.rain_formed;
      fl.evaporated += st.micro.evaporated, fl.precipitated += st.micro.precipitated;
      rep.seconds_wind += st.seconds_wind, rep.seconds_projection += st.seconds_projection;
      rep.seconds_transport += st.seconds_transport, rep.seconds_physics += st.seconds_physics;
      if (!std::isfinite(st.max_wind) || st.max_wind > 500.0)
        throw InputError(fmt::format("{}: the simulation became unstable in frame {} (wind {} m/s); lower simulation.cfl or "
                                     "simulation.time_step",
                                     file, f, st.max_wind));
      opt.progress("simulate", (f - 1 + double(step + 1) / n) / frames);
    }
    rep.step_seconds += since(t0);
    rep.steps += fl.steps;
    if (fl.unconverged)
      log(fmt::format("warning: frame {}: the pressure solver stopped at its iteration limit in {} of {} steps (max divergence {:.1e} m/s)", f,
                      fl.unconverged, fl.steps, fl.max_divergence));
    fl.iterations_mean = iters / fl.steps;
    time = f * d.output_interval;
    fl.time = time;
    rep.simulated_seconds += d.output_interval;
    rep.water_drift = std::max(rep.water_drift, model.water_drift());
    write_outputs(fl);
    rep.last_frame = f;
    double collected = 0;
    for (double p : model.precipitation) collected += p;
    log(fmt::format("frame {:>4}/{}  t = {:>6} s  {} steps of {:.2f} s  max wind {:5.1f} m/s  rain on the ground {:.3g} mm (mean)  "
                    "water drift {:.1e}  {:.2f} s",
                    f, frames, time, fl.steps, dt, fl.max_wind, collected / (cell * cell * double(rep.nx * rep.nz)), model.water_drift(),
                    since(t0)));
  }
  rep.seconds = since(t_start);
  return rep;
}

}  // namespace wg::scene
