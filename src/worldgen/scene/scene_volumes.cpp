// Scene files: the `[[volume]]` tables, one parser per kind (SCENE-FORMAT.md "Volume kinds").
#include <regex>

#include <worldgen/core/param_error.h>
#include <worldgen/core/rng.h>
#include <worldgen/scene/scene_parse.h>

namespace wg::scene {

namespace fs = std::filesystem;

namespace {

const std::vector<std::string> kTypes{"soil", "rock", "water", "cloud", "snow", "vegetation"};
const std::vector<std::string> kFunctions{"fbm", "multifractal", "hybrid_multifractal", "ridged", "hetero"};

model::ElementType parse_type(TomlReader& r, std::string_view key, model::ElementType def) {
  const std::string s = r.string(key, std::string(model::element_type_name(def)), kTypes);
  model::ElementType t{};
  model::parse_element_type(s, t);
  return t;
}

// A params struct's own validate() knows the ranges that depend on other fields; report its
// field under this volume's key path.
template <typename P>
void validate_params(const P& p, TomlReader& r) {
  try {
    p.validate();
  } catch (const ParamError& e) {
    r.fail(e.field(), e.message());
  }
}

void parse_fractal(TomlReader& t, noise::FractalParams& f) {
  noise::parse_fractal_kind(t.string("function", std::string(noise::fractal_kind_name(f.kind)), kFunctions), f.kind);
  f.octaves = int(t.integer("octaves", f.octaves, 1, 16));
  f.lacunarity = t.number("lacunarity", f.lacunarity, 1.01, 8.0);
  f.H = t.number("H", f.H, 0.0, 2.0);
  f.offset = t.number("offset", f.offset, 0.0, 4.0);
  f.gain = t.number("gain", f.gain, 0.0, 8.0);
  f.frequency = t.number_positive("frequency", f.frequency, 1e3);
  f.weights = t.numbers("weights", -1e300, 1e300);  // ranges and count: FractalParams::validate()
}

TerrainDesc parse_terrain(TomlReader& r, MaterialTable& mt, const fs::path& dir, const VolumeDesc& v) {
  TerrainDesc d;
  auto& p = d.params;
  p.box = v.box;
  p.seed = v.seed;
  p.datum = r.opt_number("datum", -1e9, 1e9, "m");
  if (auto hm = r.opt_string("heightmap")) {
    d.heightmap = dir / *hm;
    if (!fs::exists(d.heightmap)) r.fail("heightmap", fmt::format("no such file: {}", d.heightmap.string()));
    d.fit_dem = r.string("fit", "box", {"box", "dem"}) == "dem";
  } else {
    d.texel_size = r.number_positive("texel_size", d.texel_size, 1e6, "m");
    d.base_height = r.number("base_height", d.base_height, 0.0, v.box.extent().y, "m (above min.y)");
    if (!p.datum) p.datum = 0.0;  // the flat map's texels hold base_height itself
  }
  p.height_scale = r.number("height_scale", p.height_scale, 0.0, 1e5);
  p.water_level = r.opt_number("water_level", -1e9, 1e9, "m");
  p.surface_depth = r.number("surface_depth", p.surface_depth, 0.0, 1e4, "m");
  p.fallback.type = parse_type(r, "type", model::ElementType::Soil);
  p.fallback.material = mt.resolve(r, "material", "ground");
  p.bedrock_type = parse_type(r, "bedrock_type", model::ElementType::Rock);
  p.bedrock_material = mt.resolve(r, "bedrock_material", "rock");
  if (p.water_level) p.water_material = mt.resolve(r, "water_material", "water");

  TomlReader det = r.table("detail");
  p.detail.frequency = 1.0;  // cycles per texel for terrains
  parse_fractal(det, p.detail);
  p.gradient_weight = det.number("gradient_weight", p.gradient_weight, 0.0, 10.0);
  p.amplitude = det.number("amplitude", p.amplitude, 0.0, 1e4, "m");
  det.finish();

  for (auto& t : r.tables("rule")) {
    model::MaterialRule rule;
    rule.type = parse_type(t, "type", model::ElementType::Soil);
    t.require("material", "the name of a [[material]]");
    rule.material = mt.resolve(t, "material", "");
    std::tie(rule.altitude_min, rule.altitude_max) = t.range("altitude", {-1e300, 1e300}, -1e300, 1e300);
    std::tie(rule.slope_min, rule.slope_max) = t.range("slope", {0.0, 90.0}, 0.0, 90.0);
    t.finish();
    p.rules.push_back(rule);
  }

  TomlReader out = r.table("output");
  d.mesh_formats = out.strings("mesh", {"ply"}, {"ply", "obj", "glb"});
  d.heightmap_formats = out.strings("heightmap", {}, {"png", "exr", "tif", "tif16"});
  d.mesh_spacing = out.number("mesh_spacing", 0.0, 0.0, 1e6, "m");
  out.finish();
  validate_params(p, r);
  return d;
}

model::CloudLayerParams parse_cloud_layer(TomlReader& r, MaterialTable& mt, const VolumeDesc& v) {
  model::CloudLayerParams p;
  p.box = v.box;
  p.seed = v.seed;
  p.y0 = r.number("y0", v.box.lo.y, v.box.lo.y, v.box.hi.y, "m (the box's y range)");
  p.y1 = r.number("y1", v.box.hi.y, v.box.lo.y, v.box.hi.y, "m (the box's y range)");
  if (!(p.y0 < p.y1)) r.fail("y1", fmt::format("must exceed y0 ({}), got {}", p.y0, p.y1));
  p.lower = r.number("lower", 0.25 * (p.y1 - p.y0), 0.0, p.y1 - p.y0, "m");
  p.upper = r.number("upper", 0.35 * (p.y1 - p.y0), 0.0, p.y1 - p.y0 - p.lower, "m (layer thickness − lower)");
  p.n_lower = r.number("n_lower", p.n_lower, 0.0, 16.0);
  p.n_upper = r.number("n_upper", p.n_upper, 0.0, 16.0);
  p.coverage = r.number("coverage", p.coverage, -2.0, 2.0);
  p.density = r.number("density", p.density, 0.0, 1e3);
  p.edge_falloff = r.number("edge_falloff", p.edge_falloff, 0.0, 1e6, "m");
  TomlReader f = r.table("fbm");
  parse_fractal(f, p.fbm);
  f.finish();
  p.material = mt.resolve(r, "material", "cloud");
  validate_params(p, r);
  return p;
}

model::CumulusParams parse_cumulus(TomlReader& r, MaterialTable& mt, const VolumeDesc& v) {
  model::CumulusParams p;
  p.box = v.box;
  p.seed = uint64_t(r.integer("seed", int64_t(v.seed >> 1), 0, std::numeric_limits<int64_t>::max()));
  for (auto& b : r.tables("blobs")) {
    model::Blob blob;
    blob.center = b.required_vec3("center");
    blob.radius = b.number_positive("radius", 0.0, 1e9, "m");
    b.require("radius", "metres, > 0");
    b.finish();
    p.blobs.push_back(blob);
  }
  p.clouds = int(r.integer("clouds", p.clouds, 1, 1000));
  p.blob_count = int(r.integer("blob_count", p.blob_count, 1, 100000));
  std::tie(p.radius_min, p.radius_max) = r.range("radius", {p.radius_min, p.radius_max}, 1e-6, 1e9);
  p.flat_base = r.boolean("flat_base", p.flat_base);
  p.base_height = r.opt_number("base_height", v.box.lo.y, v.box.hi.y, "m (the box's y range)");
  p.noise_amplitude = r.number("noise_amplitude", p.noise_amplitude, 0.0, 1e4, "m");
  p.turbulence_amplitude = r.number("turbulence_amplitude", p.turbulence_amplitude, 0.0, 1e4, "m");
  p.noise_frequency = r.number_positive("noise_frequency", p.noise_frequency, 1e3, "1/m");
  p.turbulence_octaves = int(r.integer("turbulence_octaves", p.turbulence_octaves, 1, 12));
  p.B = r.number("B", p.B, 0.0, 1.0);
  p.max_density = r.number("max_density", p.max_density, 0.0, 1e3);
  p.k = r.number("k", p.k, 0.01, 16.0);
  p.material = mt.resolve(r, "material", "cloud");
  validate_params(p, r);
  return p;
}

model::ConstantParams parse_constant(TomlReader& r, MaterialTable& mt) {
  model::ConstantParams p;
  p.density = r.number("density", p.density, 0.0, 1e6);
  p.type = parse_type(r, "type", model::ElementType::Cloud);
  p.material = mt.resolve(r, "material", "cloud");
  return p;
}

volume::VdbFieldParams parse_vdb(TomlReader& r, MaterialTable& mt, const fs::path& dir, const VolumeDesc& v) {
  volume::VdbFieldParams p;
  p.file = dir / r.required_string("file");
  if (!fs::exists(p.file)) r.fail("file", fmt::format("no such file: {}", p.file.string()));
  p.grid = r.string("grid", p.grid);
  if (r.boolean("fit", false)) p.fit = v.box;
  p.scale = r.number("scale", p.scale, 0.0, 1e6);
  p.type = parse_type(r, "type", model::ElementType::Cloud);
  p.material = mt.resolve(r, "material", "cloud");
  return p;
}

AirMassDesc parse_air_mass(TomlReader& r, const VolumeDesc& v) {
  AirMassDesc a;
  if (r.has("temperature") && r.has("potential_temperature"))
    r.fail("potential_temperature", "give the mass's temperature or its potential_temperature, not both");
  a.temperature = r.opt_number("temperature", 150.0, 350.0, "K (at the box's min.y)");
  a.potential_temperature = r.opt_number("potential_temperature", 150.0, 500.0, "K (at the box's min.y)");
  a.lapse_rate = r.number("lapse_rate", a.lapse_rate, -20.0, 20.0, "K/km (−dT/dy)");
  a.relative_humidity = r.number("relative_humidity", a.relative_humidity, 0.0, 1.0);
  a.relative_humidity_top = r.number("relative_humidity_top", a.relative_humidity, 0.0, 1.0);
  a.wind = r.vec3("wind", a.wind, -150.0, 150.0);
  const double top = (a.temperature ? *a.temperature : a.potential_temperature.value_or(350.0)) - a.lapse_rate * 1e-3 * v.box.extent().y;
  if (top < 100.0)
    r.fail("lapse_rate", fmt::format("takes the mass below 100 K at its top ({} m above its floor): {} K", v.box.extent().y, top));
  return a;
}

}  // namespace

VolumeDesc parse_volume(TomlReader& r, MaterialTable& mt, const fs::path& dir, uint64_t world_seed) {
  VolumeDesc v;
  v.key = r.path();
  v.name = r.required_string("name");
  static const std::regex kName("[A-Za-z0-9_.-]+");
  if (!std::regex_match(v.name, kName) || v.name == "." || v.name == "..")
    r.fail("name", fmt::format("must use only letters, digits, '_', '-' and '.', got \"{}\" (it names the output file)", v.name));
  r.require("kind", "one of \"terrain\", \"cloud_layer\", \"cumulus\", \"constant\", \"vdb\", \"air_mass\"");
  v.kind = r.string("kind", "", {"terrain", "cloud_layer", "cumulus", "constant", "vdb", "air_mass"});
  v.box.lo = r.required_vec3("min");
  v.box.hi = r.required_vec3("max");
  for (int a = 0; a < 3; ++a)
    if (!(v.box.hi[a] > v.box.lo[a]))
      r.fail(fmt::format("max[{}]", a), fmt::format("must exceed min[{}] ({}), got {}", a, v.box.lo[a], v.box.hi[a]));
  if (v.kind == "air_mass") {
    if (r.has("voxel_size")) r.fail("voxel_size", "an air_mass takes the grid of [simulation] (its cell_size): remove voxel_size");
  } else {
    v.voxel_size = r.number_positive("voxel_size", 0.0, 1e6, "m");
    r.require("voxel_size", "metres, > 0");
  }
  v.priority = r.integer("priority", 0, -1000000, 1000000);
  v.seed = derive_seed(world_seed, "volume:" + v.name);
  if (v.kind == "terrain") v.params = parse_terrain(r, mt, dir, v);
  else if (v.kind == "cloud_layer") v.params = parse_cloud_layer(r, mt, v);
  else if (v.kind == "cumulus") v.params = parse_cumulus(r, mt, v);
  else if (v.kind == "constant") v.params = parse_constant(r, mt);
  else if (v.kind == "vdb") v.params = parse_vdb(r, mt, dir, v);
  else v.params = parse_air_mass(r, v);
  r.finish();
  return v;
}

}  // namespace wg::scene
