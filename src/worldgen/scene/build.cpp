#include <worldgen/scene/build.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <fcntl.h>
#include <unistd.h>

#include <worldgen/core/atomic_file.h>
#include <worldgen/core/error.h>
#include <worldgen/core/json.h>
#include <worldgen/core/parallel.h>
#include <worldgen/io/heightmap_io.h>
#include <worldgen/io/mesh_io.h>
#include <worldgen/io/vdb_io.h>
#include <worldgen/scene/bricks.h>
#include <worldgen/scene/georeference.h>

namespace wg::scene {

namespace fs = std::filesystem;

std::optional<io::Georeference> terrain_georeference(const std::vector<VolumeInstance>& instances, const Vec3d& origin, double spacing) {
  for (const auto& inst : instances)
    if (auto g = terrain_georeference(inst, origin, spacing)) return g;
  return std::nullopt;
}

std::optional<io::Georeference> terrain_georeference(const VolumeInstance& inst, const Vec3d& origin, double spacing) {
  const auto* td = std::get_if<TerrainDesc>(&inst.desc->params);
  if (!td || td->heightmap.empty() || !inst.terrain) return std::nullopt;
  auto g = io::read_georeference(td->heightmap);
  if (!g || g->width <= 0 || g->height <= 0) return std::nullopt;
  const Box3d terrain = inst.terrain->params().box;  // fit = "dem" already applied
  // geo units per metre along the scene's x (columns) and z (rows)
  const double sx = g->width * g->transform[1] / terrain.extent().x, sz = g->height * g->transform[5] / terrain.extent().z;
  const double rx = g->width * g->transform[4] / terrain.extent().x, rz = g->height * g->transform[2] / terrain.extent().z;
  const double ox = origin.x - terrain.lo.x, oz = origin.z - terrain.lo.z;
  io::Georeference out = *g;
  out.transform = {g->transform[0] + ox * sx + oz * rz, spacing * sx, spacing * rz, g->transform[3] + ox * rx + oz * sz, spacing * rx,
                   spacing * sz};
  return out;
}

namespace {

// the colour of each vertex's surface material: the terrain's rule for its altitude and slope
std::vector<Vec3f> surface_colors(const Scene& scene, const model::Terrain& t, const TriangleMesh& mesh) {
  std::vector<Vec3f> c(mesh.positions.size());
  for (size_t i = 0; i < c.size(); ++i) {
    const Vec3f& p = mesh.positions[i];
    const int32_t m = t.rule_at(p.y, t.slope_degrees(p.x, p.z)).material;
    const Vec3d col = m >= 0 && size_t(m) < scene.materials.size() ? scene.materials[size_t(m)].color : Vec3d(0.8);
    c[i] = Vec3f(float(col.x), float(col.y), float(col.z));
  }
  return c;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct FieldMaker {
  const std::string& file;
  const VolumeDesc& v;
  VolumeInstance& inst;
  uint64_t budget_bytes = 0;  // world.memory_budget_mib

  void operator()(const TerrainDesc& d) {
    model::HeightMap map;
    if (d.heightmap.empty()) {
      // procedural: a flat map whose texels set the detail's base wavelength
      map.width = std::max(2, int(std::ceil(v.box.extent().x / d.texel_size)));
      map.height = std::max(2, int(std::ceil(v.box.extent().z / d.texel_size)));
      map.metres = true;
      map.texels.assign(size_t(map.width) * size_t(map.height), float(d.base_height / std::max(d.params.height_scale, 1e-12)));
      map.source = v.key + " (procedural)";
    } else {
      try {
        map = io::read_heightmap(d.heightmap);
      } catch (const InputError& e) {
        throw KeyError(file, v.key + ".heightmap", e.what());
      }
    }
    model::TerrainParams p = d.params;
    if (d.fit_dem) {
      if (map.texel_size_x <= 0 || map.texel_size_z <= 0)
        throw KeyError(file, v.key + ".fit", fmt::format("\"dem\" needs a georeferenced DEM; {} has no texel size", map.source));
      p.box.hi.x = p.box.lo.x + map.width * map.texel_size_x;
      p.box.hi.z = p.box.lo.z + map.height * map.texel_size_z;
      inst.lattice = volume::Lattice::fit(p.box, v.voxel_size);
    }
    auto t = std::make_unique<model::Terrain>(map, p);
    inst.terrain = t.get();
    inst.field = std::move(t);
  }
  void operator()(const model::CloudLayerParams& p) { inst.field = std::make_unique<model::CloudLayer>(p); }
  void operator()(const model::CumulusParams& p) { inst.field = std::make_unique<model::Cumulus>(p); }
  void operator()(const model::ConstantParams& p) { inst.field = std::make_unique<model::Constant>(p); }
  void operator()(const AirMassDesc&) {}  // not baked: instantiate() skips air masses
  void operator()(const volume::VdbFieldParams& params) {
    try {
      volume::VdbFieldParams p = params;
      p.memory_budget = budget_bytes;
      if (p.file.extension() == ".toml") {
        // a bricked build's manifest: its bricks read as one volume
        const BrickManifest m = read_brick_manifest(p.file);
        if (m.bricks.empty()) throw InputError(fmt::format("{}: the bricked volume '{}' holds no voxels", p.file.string(), m.volume));
        for (const auto& b : m.bricks) p.bricks.push_back(p.file.parent_path() / b.file);
      }
      inst.field = volume::load_vdb_field(p);
    } catch (const InputError& e) {
      throw KeyError(file, v.key + ".file", e.what());
    }
  }
};

constexpr uint64_t kMiB = 1024 * 1024;

}  // namespace

std::string BuildReport::to_json() const {
  std::string s = fmt::format("{{\n  \"scene\": \"{}\",\n  \"seconds\": {:.3f},\n  \"estimated_bytes\": {},\n  \"volumes\": [",
                              json_escape(scene), seconds, estimated_bytes);
  for (size_t i = 0; i < volumes.size(); ++i) {
    const auto& v = volumes[i];
    std::string files;
    for (const auto& f : v.files) files += (files.empty() ? "\"" : ", \"") + json_escape(f) + "\"";
    s += fmt::format(
        "{}\n    {{\"name\": \"{}\", \"kind\": \"{}\", \"active_voxels\": {}, \"leaf_nodes\": {}, \"memory_bytes\": {}, "
        "\"estimated_bytes\": {}, \"seconds\": {:.3f}, \"bricks\": {}, \"files\": [{}]}}",
        i ? "," : "", json_escape(v.name), v.kind, v.active_voxels, v.leaf_nodes, v.memory_bytes, v.estimated_bytes,
        v.seconds, v.bricks, files);
  }
  s += "\n  ]\n}\n";
  return s;
}

std::vector<VolumeInstance> instantiate(const Scene& scene, bool refuse_over_budget, bool estimate) {
  std::vector<VolumeInstance> out;
  for (const VolumeDesc* v : scene.insertion_order()) {
    if (v->kind == "air_mass") continue;  // the simulation's initial state, not a baked volume
    VolumeInstance inst;
    inst.desc = v;
    inst.lattice = volume::Lattice::fit(v->box, v->voxel_size);
    std::visit(FieldMaker{scene.file.string(), *v, inst, scene.world.memory_budget_mib * kMiB}, v->params);
    // classifying the blocks costs 13 bytes per 8³ block: refuse lattices whose classification
    // alone would break the budget, before allocating it
    const double blocks = double(inst.lattice.voxel_count()) / double(model::kBlockVoxels);
    const double classify_bytes = 13.0 * blocks;
    if (classify_bytes > double(scene.world.memory_budget_mib * kMiB) / 4 || blocks > 1e9)
      throw BudgetError(fmt::format("{}: {}.voxel_size: {} m gives {} × {} × {} voxels; even classifying them needs {:.0f} MiB "
                                    "(a quarter of world.memory_budget_mib = {} MiB at most); use a larger voxel",
                                    scene.file.string(), v->key, v->voxel_size, inst.lattice.dims.x, inst.lattice.dims.y,
                                    inst.lattice.dims.z, classify_bytes / kMiB, scene.world.memory_budget_mib));
    if (estimate) inst.estimate = volume::estimate_memory(*inst.field, inst.lattice);
    out.push_back(std::move(inst));
  }
  if (refuse_over_budget) check_budget(scene, out);
  return out;
}

void check_budget(const Scene& scene, const std::vector<VolumeInstance>& instances) {
  uint64_t total = 0;
  for (const auto& i : instances) total += i.estimate.bytes;
  const uint64_t budget = scene.world.memory_budget_mib * kMiB;
  if (total <= budget) return;
  std::string parts;
  for (const auto& i : instances) parts += fmt::format("\n  {} ({}): {:.1f} MiB", i.desc->name, i.desc->kind, double(i.estimate.bytes) / kMiB);
  // a volume's leaves grow with the cube of 1 / voxel_size at most (with its square at a
  // surface): coarsening every voxel by the cube root of the excess always fits
  const double factor = std::ceil(std::cbrt(double(total) / double(budget)) * 20.0) / 20.0;
  throw BudgetError(fmt::format("{}: world.memory_budget_mib: the volumes need an estimated {:.1f} MiB in memory at once, above the "
                                "budget of {} MiB; raise the budget, or coarsen every voxel_size by {:.2f}× (that fits); "
                                "`worldgen build` bakes such a world brick by brick instead:{}",
                                scene.file.string(), double(total) / kMiB, scene.world.memory_budget_mib, factor, parts));
}

World bake_world(const Scene& scene, const Progress& progress, BuildReport* report) {
  World w;
  w.instances = instantiate(scene);
  bake_instances(w, progress, report);
  return w;
}

void bake_instances(World& w, const Progress& progress, BuildReport* report) {
  std::vector<const volume::BakedVolume*> earlier;
  for (auto& inst : w.instances) {
    volume::BakeOptions opt{inst.desc->name, progress};
    auto baked = volume::bake(*inst.field, inst.lattice, earlier, opt);
    if (report) {
      VolumeReport r{inst.desc->name, inst.desc->kind, {}, baked->stats().active_voxels, baked->stats().leaf_nodes,
                     baked->stats().memory_bytes, inst.estimate.bytes, baked->stats().seconds};
      report->volumes.push_back(r);
      report->estimated_bytes += inst.estimate.bytes;
    }
    earlier.push_back(baked.get());
    w.volumes.push_back(std::move(baked));
  }
}

namespace {

// Moves `from` onto `to`: a file by rename(); a folder by exchanging it with the one there (so
// `to` is never missing nor half written), the old one left at `from` for the caller to remove.
void move_into_place(const fs::path& from, const fs::path& to) {
  if (fs::is_directory(from) && fs::is_directory(to)) {
    if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_EXCHANGE) != 0)
      throw std::runtime_error(fmt::format("{}: cannot replace: {}", to.string(), std::strerror(errno)));
    return;
  }
  if (fs::is_directory(to)) fs::remove_all(to);  // a folder where a file goes
  fs::rename(from, to);
}


// Bakes volume v brick by brick (x major) into `dir`: a .vdb (and .nvdb) per brick holding
// voxels, then bricks.toml. One or two bricks are in memory at a time, each with the parts of
// the earlier volumes its priority test reads.
void write_bricks(BrickBaker& baker, const VolumeInstance& inst, size_t v, const io::VdbFileInfo& info, bool nanovdb, uint64_t budget,
                  const fs::path& dir, const Progress& progress, VolumeReport& rep) {
  const auto t0 = std::chrono::steady_clock::now();
  fs::create_directories(dir);
  const int brick_blocks = baker.brick_blocks_for(v, budget);
  const Vec3i counts = brick_counts(inst.lattice, brick_blocks);
  const std::string stage = "bake " + inst.desc->name + " (bricks)";
  std::vector<Vec3i> order;  // x major
  for (int bx = 0; bx < counts.x; ++bx)
    for (int by = 0; by < counts.y; ++by)
      for (int bz = 0; bz < counts.z; ++bz) order.emplace_back(bx, by, bz);
  // two bricks in flight where two fit the budget: one brick's write (serial) overlaps the
  // other's bake (each bake is parallel); each brick is the same bytes either way
  const size_t in_flight = thread_count() >= 2 && 2 * baker.brick_bytes_bound(v, brick_blocks) <= budget ? 2 : 1;
  std::vector<BrickResult> results(order.size());
  std::atomic<size_t> finished{0};
  progress(stage, 0.0);
  parallel_tasks(order.size(), in_flight, [&](size_t i) {
    results[i] = write_brick(baker, v, order[i], brick_blocks, info, nanovdb, dir, {{}, progress.cancelled});
    progress(stage, double(++finished) / double(order.size()));
  });
  std::vector<BrickEntry> entries;
  bool occupying = false;
  for (const BrickResult& r : results) {
    if (!r.entry) continue;
    occupying = occupying || r.occupying;
    rep.memory_bytes = std::max(rep.memory_bytes, r.memory_bytes);
    entries.push_back(*r.entry);
  }
  progress(stage, 1.0);
  baker.finished(v, occupying);
  const BrickManifest m = make_manifest(inst, info, brick_blocks, std::move(entries));
  write_file_atomic(dir / "bricks.toml", m.to_toml());
  rep.active_voxels = m.active_voxels;
  rep.leaf_nodes = m.leaf_nodes;
  rep.bricks = m.bricks.size();
  rep.seconds = seconds_since(t0);
}

}  // namespace

void move_staged_into(const fs::path& staging, const fs::path& out) {
  std::vector<fs::path> items;
  for (const auto& e : fs::directory_iterator(staging)) items.push_back(e.path());
  std::sort(items.begin(), items.end());
  for (const fs::path& from : items) {
    const std::string name = from.filename().string();
    const bool bricks = fs::is_directory(from) && fs::exists(from / "bricks.toml");
    move_into_place(from, out / name);
    // a volume now written the other way: its old files go (a bricked folder by its manifest)
    std::error_code ec;
    if (bricks) {
      fs::remove(out / (name + ".vdb"), ec);
      fs::remove(out / (name + ".nvdb"), ec);
    } else if (from.extension() == ".vdb" && fs::exists(out / from.stem() / "bricks.toml", ec)) {
      fs::remove_all(out / from.stem(), ec);
    }
  }
}

void write_terrain_outputs(const Scene& scene, const VolumeInstance& inst, io::UpAxis up,
                           const std::function<fs::path(const std::string&)>& stage) {
  if (!inst.terrain) return;
  const auto& v = *inst.desc;
  const auto& td = std::get<TerrainDesc>(v.params);
  const double texel = std::min(inst.terrain->texel_size_x(), inst.terrain->texel_size_z());
  const double spacing = td.mesh_spacing > 0 ? td.mesh_spacing : std::max(v.voxel_size, texel);
  if (!td.mesh_formats.empty()) {
    const model::TriangleMesh mesh = inst.terrain->mesh(spacing);
    io::MeshExport ex;
    ex.up = up;
    ex.name = v.name;
    ex.colors = surface_colors(scene, *inst.terrain, mesh);
    for (const auto& f : td.mesh_formats) io::write_mesh(stage(v.name + "." + f), mesh, ex);
  }
  if (!td.heightmap_formats.empty()) {
    const auto& l = inst.lattice;
    const std::vector<float> h = inst.terrain->sample_heights(l.dims.x, l.dims.z);
    // GeoTIFFs carry the DEM's georeference (pixel (0, 0) at the lattice's min corner)
    const auto geo = terrain_georeference(inst, l.origin, l.voxel);
    for (const auto& f : td.heightmap_formats) {
      if (f == "tif" || f == "tif16") {
        const std::string name = v.name + (f == "tif" ? "_height.tif" : "_height16.tif");
        if (geo) io::write_geotiff(stage(name), h, l.dims.x, l.dims.z, *geo, "worldgen terrain height, m", f == "tif" ? 32 : 16);
        else io::write_heightmap(stage(name), h, l.dims.x, l.dims.z, "height", "m", f == "tif" ? 32 : 16);
      } else {
        io::write_heightmap(stage(v.name + "_height." + f), h, l.dims.x, l.dims.z);
      }
    }
  }
}

io::VdbFileInfo volume_file_info(const Scene& scene, const VolumeDesc& v, io::UpAxis up) {
  io::VdbFileInfo info;
  info.materials = scene.material_names();
  info.up = up;
  info.extra = {{"kind", v.kind}, {"seed", std::to_string(v.seed)}, {"version", "0.1.0"}, {"voxel_size", fmt::format("{}", v.voxel_size)}};
  return info;
}

BuildReport build(const Scene& scene, const BuildOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  BuildReport report;
  report.scene = scene.file.string();
  World world;
  world.instances = instantiate(scene, false);
  uint64_t total = 0;
  for (const auto& inst : world.instances) total += inst.estimate.bytes;
  const uint64_t budget = scene.world.memory_budget_mib * kMiB;
  // above the budget every volume is baked and written brick by brick (decisions 61)
  const bool bricked = options.bricks.value_or(total > budget);
  if (!bricked) {
    check_budget(scene, world.instances);
    bake_instances(world, options.progress, &report);
  }
  BrickBaker baker(world.instances);

  // write into a staging folder beside the outputs, then move every file in
  const fs::path out = options.out_dir;
  const bool existed = fs::exists(out);
  if (existed && !fs::is_directory(out)) throw InputError(fmt::format("{}: --out exists and is not a folder", out.string()));
  fs::create_directories(out);
  const fs::path staging = out / fmt::format(".worldgen-staging-{}", ::getpid());
  struct Cleanup {
    fs::path staging, out;
    bool existed, done = false;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(staging, ec);
      release_temporary_folder(staging);
      if (!done && !existed) fs::remove(out, ec);  // only removes it if empty
    }
  } cleanup{staging, out, existed};
  adopt_temporary_folder(staging);  // before it exists: a kill -9 from here on leaves nothing
  fs::create_directories(staging);

  const io::UpAxis up = io::parse_up_axis(options.up_axis.value_or(scene.exports.up_axis));
  const bool nanovdb = options.nanovdb.value_or(scene.exports.nanovdb);
  for (size_t i = 0; i < world.instances.size(); ++i) {
    const auto& inst = world.instances[i];
    const auto& v = *inst.desc;
    if (bricked) report.volumes.push_back({v.name, v.kind, {}, 0, 0, 0, inst.estimate.bytes, 0.0});
    auto& rep = report.volumes[i];
    const auto stage = [&](const std::string& name) {
      rep.files.push_back((out / name).string());
      return staging / name;
    };
    const io::VdbFileInfo info = volume_file_info(scene, v, up);
    if (!bricked) {
      io::write_vdb(stage(v.name + ".vdb"), *world.volumes[i], info);
      if (nanovdb) io::write_nvdb(stage(v.name + ".nvdb"), *world.volumes[i], info.up);
    } else {
      write_bricks(baker, inst, i, info, nanovdb, budget, stage(v.name), options.progress, rep);
      rep.files.back() = (out / v.name / "bricks.toml").string();
    }
    write_terrain_outputs(scene, inst, up, stage);
    if (options.log)
      options.log(fmt::format("{:<16} {:>12} active voxels {:>9.1f} MiB {:>7.2f} s{}", v.name, rep.active_voxels,
                              double(rep.memory_bytes) / kMiB, rep.seconds,
                              bricked ? fmt::format(" in {} bricks (the largest's memory)", rep.bricks) : std::string()));
  }
  move_staged_into(staging, out);
  cleanup.done = true;
  report.seconds = seconds_since(t0);
  return report;
}

}  // namespace wg::scene
