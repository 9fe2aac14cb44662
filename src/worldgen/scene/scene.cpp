// Scene files, stage 1 and 2: TOML → validated Scene (SCENE-FORMAT.md).
#include <worldgen/scene/scene.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>

#include <worldgen/core/message.h>
#include <worldgen/core/rng.h>
#include <worldgen/render/solar_position.h>
#include <worldgen/scene/scene_parse.h>
#include <worldgen/scene/toml_reader.h>

namespace wg::scene {

namespace fs = std::filesystem;

std::vector<const VolumeDesc*> Scene::insertion_order() const {
  std::vector<const VolumeDesc*> v;
  for (const auto& d : volumes) v.push_back(&d);
  std::stable_sort(v.begin(), v.end(), [](const VolumeDesc* a, const VolumeDesc* b) { return a->priority > b->priority; });
  return v;
}

std::vector<std::string> Scene::material_names() const {
  std::vector<std::string> n;
  for (const auto& m : materials) n.push_back(m.name);
  return n;
}

std::optional<MaterialDesc> builtin_material(const std::string& name) {
  MaterialDesc m;
  m.name = name;
  m.builtin = true;
  if (name == "cloud") {
    m.color = Vec3d(1.0);
    m.sigma_s = Vec3d(0.05);
    m.sigma_a = Vec3d(0.0005);
    m.phase_g = 0.85;
  } else if (name == "water") {
    // a smooth dielectric (Fresnel gives its reflection) around a lake's absorbing,
    // slightly turbid medium: red absorbed first, as in real water
    m.color = {0.02, 0.06, 0.08};
    m.kd = 0.0;
    m.kt = 1.0;
    m.ior = 1.333;
    m.sigma_a = {0.45, 0.07, 0.03};
    m.sigma_s = Vec3d(0.02);
  } else if (name == "ground") {
    m.color = {0.25, 0.3, 0.18};
  } else if (name == "rock") {
    m.color = {0.4, 0.38, 0.35};
  } else {
    return std::nullopt;
  }
  return m;
}

int32_t MaterialTable::resolve(TomlReader& r, std::string_view key, const std::string& default_name) {
  const std::string name = r.string(key, default_name);
  for (size_t i = 0; i < scene.materials.size(); ++i)
    if (scene.materials[i].name == name) return int32_t(i);
  // the documented defaults exist without being declared
  if (name == default_name) {
    if (auto m = builtin_material(name)) {
      scene.materials.push_back(*m);
      return int32_t(scene.materials.size() - 1);
    }
  }
  std::string known;
  for (const auto& m : scene.materials) known += (known.empty() ? "" : ", ") + m.name;
  r.fail(key, fmt::format("unknown material \"{}\" (defined: {})", name, known.empty() ? "none" : known));
}

namespace {

void parse_world(TomlReader r, WorldDesc& w) {
  w.seed = uint64_t(r.integer("seed", 0, 0, std::numeric_limits<int64_t>::max()));
  w.memory_budget_mib = uint64_t(r.integer("memory_budget_mib", 8192, 1, 1 << 24));
  r.finish();
}

void parse_export(TomlReader r, ExportDesc& e) {
  e.up_axis = r.string("up_axis", e.up_axis, {"y", "z"});
  e.nanovdb = r.boolean("nanovdb", e.nanovdb);
  r.finish();
}

void parse_camera(TomlReader r, CameraDesc& c) {
  c.position = r.vec3("position", c.position);
  c.look_at = r.vec3("look_at", c.look_at);
  c.up = r.vec3("up", c.up);
  c.fov = r.number_open("fov", c.fov, 0.0, 180.0, "degrees");
  c.width = int(r.integer("width", c.width, 1, 16384));
  c.height = int(r.integer("height", c.height, 1, 16384));
  if (r.is_string("exposure")) {
    if (r.string("exposure", "auto") != "auto")
      r.fail("exposure", fmt::format("must be a number of EV in [-30, 30] or \"auto\", got \"{}\"", *r.opt_string("exposure")));
    c.auto_exposure = true;
  } else if (r.has("exposure")) {
    c.exposure = r.number("exposure", 0.0, -30.0, 30.0, "EV (or \"auto\")");
  }
  c.tone = r.string("tone", c.tone, {"none", "aces"});
  if (length(c.look_at - c.position) <= 0) r.fail("look_at", "must differ from position");
  if (length(cross(c.look_at - c.position, c.up)) <= 1e-9 * length(c.look_at - c.position) * length(c.up))
    r.fail("up", "must not be parallel to the viewing direction (or zero)");
  r.finish();
}

void parse_render(TomlReader r, RenderDesc& d) {
  d.integrator = r.string("integrator", d.integrator, {"raycast", "volpath"});
  d.spp = int(r.integer("spp", d.spp, 1, 1 << 16));
  d.time = r.number("time", d.time, 0.0, 1e7, "s");
  d.max_depth = int(r.integer("max_depth", d.max_depth, -1, 1024));
  if (d.max_depth == 0) r.fail("max_depth", "must be -1 (unlimited) or in [1, 1024], got 0");
  d.filter = r.string("filter", d.filter, {"nearest", "trilinear"});
  r.finish();
}

void parse_sky(TomlReader r, SkyDesc& s, CameraDesc& camera, const TomlReader& camera_table) {
  s.model = r.string("model", s.model, {"gradient", "physical"});
  if (s.model == "gradient") {
    s.zenith = r.vec3("zenith", s.zenith, 0.0, 1e6);
    s.horizon = r.vec3("horizon", s.horizon, 0.0, 1e6);
    r.finish();
    return;
  }
  for (const char* k : {"zenith", "horizon"})
    if (r.has(k)) r.fail(k, "applies to model = \"gradient\" only (the physical sky's colours come from the model)");
  s.turbidity = r.number("turbidity", s.turbidity, 1.0, 10.0);
  s.ground_albedo = r.rgb("ground_albedo", s.ground_albedo, 0.0, 1.0);
  const double scale = r.number("scale", 1.0, 0.0, 1e6);
  s.sun_scale = scale * r.number("sun_scale", 1.0, 0.0, 1e6);
  s.sky_scale = scale * r.number("sky_scale", 1.0, 0.0, 1e6);
  const auto dir = r.opt_vec3("sun_direction");
  const bool any_place = r.has("latitude") || r.has("longitude") || r.has("date") || r.has("time") || r.has("utc_offset");
  if (dir && any_place) r.fail("sun_direction", "give the sun either by sun_direction or by latitude/longitude/date/time, not both");
  if (dir) {
    if (length(*dir) <= 0) r.fail("sun_direction", "must not be zero");
    s.sun_direction = normalize(*dir);
  }
  if (any_place) {
    for (const char* k : {"latitude", "longitude", "date", "time"})
      r.require(k, "with the sun given by place and time: latitude, longitude, date and time");
    s.located = true;
    s.latitude = r.number("latitude", 0.0, -90.0, 90.0, "degrees north");
    s.longitude = r.number("longitude", 0.0, -180.0, 180.0, "degrees east");
    const auto date = *r.opt_date("date");
    s.year = date[0], s.month = date[1], s.day = date[2];
    s.hour = *r.opt_clock_time("time");
    // local time: the zone's offset, by default the nominal zone of the longitude
    s.utc_offset = r.number("utc_offset", std::round(s.longitude / 15.0), -14.0, 14.0, "hours");
    render::SolarTime st;
    st.year = s.year, st.month = s.month, st.day = s.day, st.hour = s.hour, st.utc_offset_hours = s.utc_offset;
    const render::SunAngles a = render::solar_position(s.latitude, s.longitude, st);
    s.sun_elevation = a.elevation_deg;
    s.sun_azimuth = a.azimuth_deg;
    s.sun_direction = Vec3d(render::sun_direction(a));
  }
  r.finish();
  // physical radiances want an exposure and a tone curve: auto and ACES unless the camera says
  if (!camera_table.has("exposure")) camera.auto_exposure = true;
  if (!camera_table.has("tone")) camera.tone = "aces";
}

void parse_atmosphere(TomlReader r, AtmosphereDesc& a) {
  if (!r.present()) return;
  a.enabled = true;
  a.density = r.number("density", a.density, 0.0, 100.0, "× the Rayleigh scattering of sea-level air");
  a.haze = r.number("haze", a.haze, 0.0, 100.0, "× the Mie (aerosol) scattering of sea-level air");
  a.sea_level = r.number("sea_level", a.sea_level, -1e5, 1e5, "m (the y of altitude 0)");
  a.top = r.opt_number("top", -1e5, 1e6, "m (the y of the air's ceiling)");
  if (a.top && *a.top <= a.sea_level - 20000.0) r.fail("top", fmt::format("must be above sea_level − 20 km, got {}", *a.top));
  r.finish();
}

// The physical sky's sun: exactly one sun light, its direction from the sky's keys or its own.
void resolve_sun(TomlReader root, Scene& scene) {
  SkyDesc& s = scene.sky;
  if (s.model != "physical") return;
  TomlReader sky = root.table("sky");
  auto lights = root.tables("light");
  int sun_index = -1;
  for (size_t i = 0; i < scene.lights.size(); ++i) {
    if (scene.lights[i].kind != "sun") continue;
    if (sun_index >= 0)
      lights[i].fail("kind", "with sky.model = \"physical\" the sky has one sun: remove the second sun light");
    sun_index = int(i);
    if (lights[i].has("irradiance"))
      lights[i].fail("irradiance", "with sky.model = \"physical\" the sun's irradiance comes from the sky model (scale it with sky.sun_scale)");
  }
  const bool sky_gives = s.located || sky.has("sun_direction");
  if (sun_index >= 0) {
    LightDesc& l = scene.lights[size_t(sun_index)];
    if (sky_gives && lights[size_t(sun_index)].has("direction"))
      lights[size_t(sun_index)].fail("direction", "the sky already places the sun (sky.sun_direction or latitude/longitude/date/time): remove one");
    if (!sky_gives) {
      if (!lights[size_t(sun_index)].has("direction"))
        lights[size_t(sun_index)].fail("direction", "with sky.model = \"physical\" the sun needs a direction here, or sky.sun_direction, or sky.latitude/longitude/date/time");
      s.sun_direction = normalize(l.direction);
      s.sun_elevation = std::asin(std::clamp(s.sun_direction.y, -1.0, 1.0)) * 180.0 / M_PI;
    }
    l.direction = s.sun_direction;
    l.from_sky = true;
  } else {
    if (!sky_gives)
      sky.fail("model", "\"physical\" needs the sun's position: sky.sun_direction, sky.latitude/longitude/date/time, or a [[light]] kind = \"sun\" with its direction");
    LightDesc l;
    l.kind = "sun";
    l.direction = s.sun_direction;
    l.from_sky = true;
    scene.lights.push_back(l);
  }
  if (!s.located) {
    // the direction's angles, azimuth clockwise from north (−z) through east (+x)
    s.sun_elevation = std::asin(std::clamp(s.sun_direction.y, -1.0, 1.0)) * 180.0 / M_PI;
    s.sun_azimuth = std::fmod(std::atan2(s.sun_direction.x, -s.sun_direction.z) * 180.0 / M_PI + 360.0, 360.0);
  }
}

LightDesc parse_light(TomlReader r) {
  LightDesc l;
  l.kind = r.string("kind", "sun", {"sun", "point"});
  if (l.kind == "sun") {
    l.direction = r.vec3("direction", l.direction);
    if (length(l.direction) <= 0) r.fail("direction", "must not be zero");
    l.irradiance = r.vec3("irradiance", l.irradiance, 0.0, 1e9);
  } else {
    l.position = r.required_vec3("position");
    l.intensity = r.vec3("intensity", Vec3d(100.0), 0.0, 1e12);
  }
  r.finish();
  return l;
}

MaterialDesc parse_material(TomlReader r) {
  MaterialDesc m;
  m.name = r.required_string("name");
  m.color = r.vec3("color", m.color, 0.0, 1.0);
  m.kd = r.number("kd", m.kd, 0.0, 1.0);
  m.ks = r.number("ks", m.ks, 0.0, 1.0);
  m.shininess = r.number("shininess", m.shininess, 0.0, 1e5);
  m.kr = r.number("kr", m.kr, 0.0, 1.0);
  m.kt = r.number("kt", m.kt, 0.0, 1.0);
  m.ior = r.number("ior", m.ior, 1.0, 4.0);
  m.sigma_s = r.rgb("sigma_s", m.sigma_s, 0.0, 1e6, "1/m");
  m.sigma_a = r.rgb("sigma_a", m.sigma_a, 0.0, 1e6, "1/m");
  m.phase_g = r.number_open("phase_g", m.phase_g, -1.0, 1.0);
  m.emission = r.vec3("emission", m.emission, 0.0, 1e9);
  // the BSDF's lobes share the energy that reaches the surface
  const double sum = m.kd + m.ks + m.kr + m.kt;
  if (sum > 1.0 + 1e-9)
    r.fail("", fmt::format("kd + ks + kr + kt must not exceed 1 (energy conservation), got {} + {} + {} + {} = {}{}", m.kd, m.ks, m.kr, m.kt,
                           sum, r.has("kd") ? "" : " (kd defaults to 1: set it, e.g. kd = " + fmt::format("{}", std::max(0.0, 1.0 - m.ks - m.kr - m.kt)) + ")"));
  r.finish();
  return m;
}

ObjectDesc parse_object(TomlReader r, MaterialTable& mt, const fs::path& dir, const std::vector<VolumeDesc>& volumes) {
  ObjectDesc o;
  r.require("shape", "one of \"sphere\", \"plane\", \"box\", \"mesh\", \"terrain_mesh\"");
  o.shape = r.string("shape", "", {"sphere", "plane", "box", "mesh", "terrain_mesh"});
  if (o.shape == "sphere") {
    o.center = r.required_vec3("center");
    o.radius = r.number_positive("radius", 1.0, 1e12, "m");
  } else if (o.shape == "plane") {
    o.point = r.vec3("point", o.point);
    o.normal = r.vec3("normal", o.normal);
    if (length(o.normal) <= 0) r.fail("normal", "must not be zero");
  } else if (o.shape == "box") {
    o.box = {r.required_vec3("min"), r.required_vec3("max")};
    if (o.box.empty()) r.fail("max", "must exceed min on every axis");
  } else if (o.shape == "mesh") {
    o.file = dir / r.required_string("file");
    const auto ext = o.file.extension().string();
    if (ext != ".ply" && ext != ".obj") r.fail("file", fmt::format("must be a .ply or .obj mesh, got \"{}\"", o.file.string()));
    if (!fs::exists(o.file)) r.fail("file", fmt::format("no such file: {}", o.file.string()));
  } else {
    o.terrain = r.required_string("terrain");
    const bool found = std::any_of(volumes.begin(), volumes.end(),
                                   [&](const VolumeDesc& v) { return v.name == o.terrain && v.kind == "terrain"; });
    if (!found) r.fail("terrain", fmt::format("names no terrain volume: \"{}\"", o.terrain));
  }
  r.require("material", "the name of a [[material]]");
  o.material = mt.resolve(r, "material", "");
  r.finish();
  return o;
}

void parse_simulation(TomlReader r, Scene& scene) {
  SimulationDesc& d = scene.simulation;
  d.seed = derive_seed(scene.world.seed, "simulation");
  if (!r.present()) return;
  d.present = true;
  const auto lo = r.opt_vec3("min"), hi = r.opt_vec3("max");
  if (bool(lo) != bool(hi)) r.fail(lo ? "max" : "min", "give the domain's min and max together (or neither: the air masses' union)");
  if (lo) {
    d.domain = {*lo, *hi};
    for (int a = 0; a < 3; ++a)
      if (!(d.domain.hi[a] > d.domain.lo[a]))
        r.fail(fmt::format("max[{}]", a), fmt::format("must exceed min[{}] ({}), got {}", a, d.domain.lo[a], d.domain.hi[a]));
  } else {
    bool any = false;
    for (const auto& v : scene.volumes) {
      if (v.kind != "air_mass") continue;
      d.domain = any ? Box3d{min(d.domain.lo, v.box.lo), max(d.domain.hi, v.box.hi)} : v.box;
      any = true;
    }
    if (!any) r.fail("min", "the domain needs min and max, or at least one [[volume]] kind = \"air_mass\"");
  }
  d.cell_size = r.number_positive("cell_size", d.cell_size, 1e5, "m");
  const Vec3d ext = d.domain.extent();
  for (int a = 0; a < 3; ++a) {
    const double cells = std::ceil(ext[a] / d.cell_size - 1e-9);
    if (cells < 3)
      r.fail("cell_size", fmt::format("gives {} cells along {} ({} m); the domain needs at least 3 per axis", cells, "xyz"[a], ext[a]));
    if (cells > 100000)
      r.fail("cell_size", fmt::format("gives {:.3g} cells along {} ({} m); at most 100000 per axis", cells, "xyz"[a], ext[a]));
  }
  d.time_step = r.opt_number("time_step", 1e-3, 600.0, "s");
  d.cfl = r.number_open("cfl", d.cfl, 0.0, 2.0);
  d.max_time_step = r.number("max_time_step", d.max_time_step, 1e-3, 600.0, "s");
  d.physics_time_step = r.number("physics_time_step", d.physics_time_step, 0.0, 600.0, "s (0: one sub-step a step)");
  if (d.physics_time_step > 0.0 && d.physics_time_step < 0.01)
    r.fail("physics_time_step", fmt::format("must be 0 (one sub-step a step) or in [0.01, 600] s, got {}", d.physics_time_step));
  d.pressure_tolerance = r.number("pressure_tolerance", d.pressure_tolerance, 0.0, 0.01, "m/s");
  d.duration = r.number_positive("duration", d.duration, 1e7, "s");
  d.output_interval = r.number_positive("output_interval", d.output_interval, 1e6, "s");
  if (d.duration / d.output_interval > 1e6)
    r.fail("output_interval", fmt::format("gives {:.3g} frames for duration {} s; at most 1e6 frames", d.duration / d.output_interval, d.duration));
  if (d.time_step && *d.time_step > d.output_interval)
    r.fail("time_step", fmt::format("must not exceed output_interval ({} s), got {}", d.output_interval, *d.time_step));
  d.surface_pressure = r.number("surface_pressure", d.surface_pressure, 30000.0, 120000.0, "Pa");
  d.lateral = r.string("lateral", d.lateral, {"open", "periodic"});
  d.rain = r.boolean("rain", d.rain);
  d.obstacles = r.boolean("obstacles", d.obstacles);
  if (r.has("seed")) d.seed = uint64_t(r.integer("seed", 0, 0, std::numeric_limits<int64_t>::max()));
  d.max_rain_drops = r.integer("max_rain_drops", d.max_rain_drops, 0, 100000000);
  d.drop_radius = r.number("drop_radius", d.drop_radius, 0.0, 1e4, "m (0: cell_size / 25)");
  d.temperature = r.number("temperature", d.temperature, 150.0, 350.0, "K (at the domain's floor)");
  d.lapse_rate = r.number("lapse_rate", d.lapse_rate, -20.0, 20.0, "K/km (−dT/dy)");
  d.relative_humidity = r.number("relative_humidity", d.relative_humidity, 0.0, 1.0);
  d.wind = r.vec3("wind", d.wind, -150.0, 150.0);
  TomlReader c = r.table("constants");
  sim::Constants& k = d.constants;
  k.Rd = c.number_positive("Rd", k.Rd, 1e4, "J/(kg K)");
  k.cp = c.number_positive("cp", k.cp, 1e5, "J/(kg K)");
  k.Lv = c.number("Lv", k.Lv, 0.0, 1e8, "J/kg");
  k.p0 = c.number_positive("p0", k.p0, 1e6, "Pa");
  k.g = c.number("g", k.g, 0.0, 100.0, "m/s²");
  k.kappa = c.number_open("kappa", k.kappa, 0.0, 1.0);
  c.finish();
  r.finish();
  // the masses must reach into the domain, and a run must keep the dry air's temperature positive
  for (const auto& v : scene.volumes) {
    if (v.kind != "air_mass") continue;
    bool overlaps = true;
    for (int a = 0; a < 3; ++a) overlaps = overlaps && v.box.lo[a] < d.domain.hi[a] && v.box.hi[a] > d.domain.lo[a];
    if (!overlaps) throw KeyError(scene.file.string(), v.key + ".min", fmt::format("air mass \"{}\" lies outside the simulation domain", v.name));
  }
  if (d.temperature - d.lapse_rate * 1e-3 * ext.y < 100.0)
    r.fail("lapse_rate", fmt::format("takes the background below 100 K at the domain's top ({} m up)", ext.y));
}

}  // namespace

Scene parse_scene(const std::string& text, const fs::path& file) {
  const std::string fname = file.string();
  toml::table root;
  try {
    root = toml::parse(text, fname);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", fname, b.line, b.column, quote(e.description())));
  }
  Scene scene;
  scene.file = file;
  const fs::path dir = file.parent_path();
  TomlReader r(&root, "", fname);
  parse_world(r.table("world"), scene.world);
  parse_export(r.table("export"), scene.exports);
  parse_camera(r.table("camera"), scene.camera);
  parse_render(r.table("render"), scene.render);
  parse_sky(r.table("sky"), scene.sky, scene.camera, r.table("camera"));
  parse_atmosphere(r.table("atmosphere"), scene.atmosphere);
  for (auto& t : r.tables("light")) scene.lights.push_back(parse_light(t));
  resolve_sun(r, scene);
  for (auto& t : r.tables("material")) {
    MaterialDesc m = parse_material(t);
    for (const auto& other : scene.materials)
      if (other.name == m.name) t.fail("name", fmt::format("material \"{}\" is defined twice", m.name));
    scene.materials.push_back(std::move(m));
  }
  MaterialTable mt{scene};
  auto vtables = r.tables("volume");
  for (size_t i = 0; i < vtables.size(); ++i) {
    VolumeDesc v = parse_volume(vtables[i], mt, dir, scene.world.seed);
    v.order = i;
    for (const auto& other : scene.volumes)
      if (other.name == v.name) vtables[i].fail("name", fmt::format("volume \"{}\" is defined twice", v.name));
    scene.volumes.push_back(std::move(v));
  }
  for (auto& t : r.tables("object")) scene.objects.push_back(parse_object(t, mt, dir, scene.volumes));
  parse_simulation(r.table("simulation"), scene);
  for (const auto& v : scene.volumes)
    if (v.kind == "air_mass" && !scene.simulation.present)
      throw KeyError(fname, v.key + ".kind", "an air_mass needs a [simulation] table (the weather model's grid and clock)");
  scene.text = text;
  r.finish();
  return scene;
}

Scene load_scene(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open scene file", file.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scene(ss.str(), file);
}

std::string scene_datetime(const Scene& scene, double t) {
  const SkyDesc& s = scene.sky;
  const int y = s.located ? s.year : 2000, mo = s.located ? s.month : 1, d0 = s.located ? s.day : 1;
  const double h0 = s.located ? s.hour : 0.0;
  const long total = std::lround(h0 * 3600.0 + t);
  // days from civil (Howard Hinnant's algorithm), then back
  const auto days_from_civil = [](long y_, unsigned m_, unsigned d_) {
    y_ -= m_ <= 2;
    const long era = (y_ >= 0 ? y_ : y_ - 399) / 400;
    const unsigned yoe = unsigned(y_ - era * 400), doy = (153 * (m_ + (m_ > 2 ? -3 : 9)) + 2) / 5 + d_ - 1;
    return era * 146097 + long(yoe * 365 + yoe / 4 - yoe / 100 + doy) - 719468;
  };
  long z = days_from_civil(y, unsigned(mo), unsigned(d0)) + total / 86400 + 719468;
  const long sec = total % 86400;
  const long era = (z >= 0 ? z : z - 146096) / 146097;
  const unsigned doe = unsigned(z - era * 146097), yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const unsigned doy = doe - (365 * yoe + yoe / 4 - yoe / 100), mp = (5 * doy + 2) / 153;
  const unsigned dd = doy - (153 * mp + 2) / 5 + 1, mm = mp < 10 ? mp + 3 : mp - 9;
  const long yy = long(yoe) + era * 400 + (mm <= 2);
  return fmt::format("{:04d}:{:02d}:{:02d} {:02d}:{:02d}:{:02d}", yy, mm, dd, sec / 3600, sec / 60 % 60, sec % 60);
}


}  // namespace wg::scene
