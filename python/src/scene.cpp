// worldgen.Scene (from TOML text, a file or a dict, validated exactly as the command line
// does, with its messages), worldgen.build (to .vdb files) and worldgen.bake → World with
// dense numpy crops of every volume's grids and their world bounds.
#include "common.h"

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <tuple>

#include <fmt/format.h>
#include <nanobind/stl/filesystem.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>
#include <toml++/toml.h>

#include <worldgen/core/atomic_file.h>
#include <worldgen/core/error.h>
#include <worldgen/io/vdb_io.h>
#include <worldgen/scene/bricks.h>
#include <worldgen/scene/build.h>
#include <worldgen/scene/scene.h>

namespace wgpy {

namespace {

using wg::scene::Scene;

// a Python value as TOML (bool before int: Python's bool is an int)
void put(toml::table& t, const std::string& key, nb::handle v, const std::string& path, const std::string& file);

toml::array to_array(nb::handle list, const std::string& path, const std::string& file);

std::unique_ptr<toml::node> to_node(nb::handle v, const std::string& path, const std::string& file) {
  if (nb::isinstance<nb::bool_>(v)) return std::make_unique<toml::value<bool>>(nb::cast<bool>(v));
  if (nb::isinstance<nb::int_>(v)) return std::make_unique<toml::value<int64_t>>(nb::cast<int64_t>(v));
  if (nb::isinstance<nb::float_>(v)) return std::make_unique<toml::value<double>>(nb::cast<double>(v));
  if (nb::isinstance<nb::str>(v)) return std::make_unique<toml::value<std::string>>(nb::cast<std::string>(v));
  if (PyObject_HasAttrString(v.ptr(), "__fspath__"))  // pathlib paths
    return std::make_unique<toml::value<std::string>>(nb::cast<std::string>(nb::str(v)));
  // dates and times as tomllib gives them
  static nb::handle dt = nb::module_::import_("datetime").release();  // kept for the process (never destroyed after the interpreter)
  const auto get = [&](const char* a) { return nb::cast<int>(v.attr(a)); };
  const auto time_of = [&] {
    return toml::time{uint8_t(get("hour")), uint8_t(get("minute")), uint8_t(get("second")), uint32_t(get("microsecond")) * 1000u};
  };
  if (nb::isinstance(v, dt.attr("datetime"))) {
    const toml::date d{get("year"), unsigned(get("month")), unsigned(get("day"))};
    nb::object off = v.attr("utcoffset")();
    if (off.is_none()) return std::make_unique<toml::value<toml::date_time>>(toml::date_time{d, time_of()});
    const int minutes = int(nb::cast<double>(off.attr("total_seconds")()) / 60.0);
    return std::make_unique<toml::value<toml::date_time>>(toml::date_time{d, time_of(), toml::time_offset{0, int16_t(minutes)}});
  }
  if (nb::isinstance(v, dt.attr("date")))
    return std::make_unique<toml::value<toml::date>>(toml::date{get("year"), unsigned(get("month")), unsigned(get("day"))});
  if (nb::isinstance(v, dt.attr("time"))) return std::make_unique<toml::value<toml::time>>(time_of());
  if (nb::isinstance<nb::dict>(v)) {
    auto t = std::make_unique<toml::table>();
    for (auto [k, x] : nb::borrow<nb::dict>(v)) {
      if (!nb::isinstance<nb::str>(k)) throw wg::KeyError(file, path, "table keys must be strings");
      const std::string key = nb::cast<std::string>(k);
      put(*t, key, x, path.empty() ? key : path + "." + key, file);
    }
    return t;
  }
  if (nb::isinstance<nb::list>(v) || nb::isinstance<nb::tuple>(v)) return std::make_unique<toml::array>(to_array(v, path, file));
  if (PyObject_HasAttrString(v.ptr(), "tolist"))  // numpy arrays and scalars
    return to_node(v.attr("tolist")(), path, file);
  throw wg::KeyError(file, path, fmt::format("a {} has no TOML form (use numbers, strings, booleans, dates, lists and dicts)",
                                             nb::cast<std::string>(nb::str(v.type().attr("__name__")))));
}

toml::array to_array(nb::handle list, const std::string& path, const std::string& file) {
  toml::array a;
  size_t i = 0;
  for (nb::handle x : list) {
    auto n = to_node(x, fmt::format("{}[{}]", path, i++), file);
    a.push_back(std::move(*n));
  }
  return a;
}

void put(toml::table& t, const std::string& key, nb::handle v, const std::string& path, const std::string& file) {
  auto n = to_node(v, path, file);
  t.insert_or_assign(key, std::move(*n));
}

Scene from_dict(const nb::dict& d, const std::string& file) {
  toml::table root;
  for (auto [k, x] : d) {
    if (!nb::isinstance<nb::str>(k)) throw wg::KeyError(file, "", "table keys must be strings");
    const std::string key = nb::cast<std::string>(k);
    put(root, key, x, key, file);
  }
  std::ostringstream text;
  text << root;
  return wg::scene::parse_scene(text.str(), file);
}

nb::object json_loads(const std::string& s) { return nb::module_::import_("json").attr("loads")(s); }

struct PyWorld {
  std::shared_ptr<const Scene> scene;
  std::shared_ptr<wg::scene::World> world;
};

// A dense crop [a, b) (index space) as World.dense and read_dense return it: the box and its
// 12 bytes a voxel checked against `budget_mib` (named `budget_key` in the message), then
// fill(dims, density, type, material) with the interpreter released; numpy arrays in numpy's
// [z][y][x] order (x fastest), as OpenVDB's copyToArray gives for a (z, y, x) array.
nb::dict dense_crop(const char* verb, const std::string& what, const wg::Vec3i& a, const wg::Vec3i& b, uint64_t budget_mib,
                    const char* budget_key, const std::function<void(const wg::Vec3i&, float*, int32_t*, int32_t*)>& fill) {
  if (!(b.x > a.x && b.y > a.y && b.z > a.z))
    throw nb::value_error(
        fmt::format("{}: hi must exceed lo on every axis, got lo ({}, {}, {}), hi ({}, {}, {})", verb, a.x, a.y, a.z, b.x, b.y, b.z).c_str());
  const wg::Vec3i d = b - a;
  const uint64_t cells = uint64_t(d.x) * uint64_t(d.y) * uint64_t(d.z);
  if (cells * 12 > budget_mib * 1024 * 1024)
    throw wg::BudgetError(fmt::format("{} {}: a {} × {} × {} crop needs {:.0f} MiB, above {} ({} MiB)", verb, what, d.x, d.y, d.z,
                                      double(cells * 12) / 1048576.0, budget_key, budget_mib));
  std::vector<float> dens(cells);
  std::vector<int32_t> type(cells), mat(cells);
  {
    nb::gil_scoped_release release;
    fill(d, dens.data(), type.data(), mat.data());
  }
  const std::vector<size_t> shape = {size_t(d.z), size_t(d.y), size_t(d.x)};
  nb::dict out;
  out["density"] = to_numpy(std::move(dens), shape);
  out["type"] = to_numpy(std::move(type), shape);
  out["material"] = to_numpy(std::move(mat), shape);
  out["index_min"] = a;
  out["index_max"] = b;
  return out;
}

const wg::volume::BakedVolume& volume_named(const PyWorld& w, const std::string& name) {
  for (const auto& v : w.world->volumes)
    if (v->name() == name) return *v;
  std::string names;
  for (const auto& v : w.world->volumes) names += (names.empty() ? "" : ", ") + v->name();
  throw nb::key_error(fmt::format("no volume \"{}\" in this world (it has: {})", name, names).c_str());
}

// A scene's volumes made ready to bake, kept per process for the brick tasks of
// worldgen.dask (a worker bakes many bricks of one scene): keyed by the scene's file and text.
struct Instances {
  Scene scene;
  std::vector<wg::scene::VolumeInstance> instances;
};

std::shared_ptr<const Instances> instances_of(const Scene& scene) {
  static std::mutex mutex;
  static std::vector<std::pair<std::string, std::shared_ptr<const Instances>>> cache;  // the last two scenes
  const std::string key = scene.file.string() + '\0' + scene.text;
  std::lock_guard lock(mutex);
  for (const auto& [k, v] : cache)
    if (k == key) return v;
  auto made = std::make_shared<Instances>();
  made->scene = scene;
  made->instances = wg::scene::instantiate(made->scene, false, false);
  cache.emplace_back(key, made);
  if (cache.size() > 2) cache.erase(cache.begin());
  return made;
}

nb::dict entry_dict(const wg::scene::BrickEntry& e) {
  nb::dict d;
  d["index"] = e.index;
  d["blocks_lo"] = e.blocks.lo;
  d["blocks_hi"] = e.blocks.hi;
  d["file"] = e.file;
  d["active_voxels"] = e.active_voxels;
  d["leaf_nodes"] = e.leaf_nodes;
  d["file_bytes"] = e.file_bytes;
  return d;
}

wg::io::UpAxis up_of(const Scene& scene, const std::optional<std::string>& up_axis) {
  if (up_axis && *up_axis != "y" && *up_axis != "z") throw wg::InputError(fmt::format("up_axis: must be \"y\" or \"z\", got \"{}\"", *up_axis));
  return wg::io::parse_up_axis(up_axis.value_or(scene.exports.up_axis));
}

void bind_bricks(nb::module_& m) {
  // the pieces of a bricked build, for worldgen.dask: each call is independent of the others
  // but for the earlier volumes' occupancy, which the caller passes
  m.def(
      "_brick_plan",
      [](const Scene& scene) {
        nb::gil_scoped_release release;
        auto in = instances_of(scene);
        const wg::scene::BrickBaker baker(in->instances);
        const uint64_t budget = scene.world.memory_budget_mib * 1024 * 1024;
        std::vector<std::tuple<std::string, std::string, int, wg::Vec3i>> plan;
        for (size_t v = 0; v < in->instances.size(); ++v) {
          const int b = baker.brick_blocks_for(v, budget);
          plan.emplace_back(in->instances[v].desc->name, in->instances[v].desc->kind, b, wg::scene::brick_counts(in->instances[v].lattice, b));
        }
        return plan;
      },
      nb::arg("scene"), "Per volume in insertion order: (name, kind, brick_blocks, bricks per axis).");
  m.def(
      "_write_brick",
      [](const Scene& scene, size_t volume, wg::Vec3i index, int brick_blocks, std::vector<bool> occupying, const std::filesystem::path& dir,
         std::optional<std::string> up_axis, std::optional<bool> nanovdb) -> nb::object {
        wg::scene::BrickResult r;
        {
          nb::gil_scoped_release release;
          auto in = instances_of(scene);
          if (volume >= in->instances.size() || occupying.size() != volume)
            throw wg::InputError(fmt::format("_write_brick: volume {} of {} with {} occupancy flags", volume, in->instances.size(), occupying.size()));
          wg::scene::BrickBaker baker(in->instances);
          for (size_t u = 0; u < volume; ++u) baker.finished(u, occupying[u]);
          const auto info = wg::scene::volume_file_info(in->scene, *in->instances[volume].desc, up_of(scene, up_axis));
          std::filesystem::create_directories(dir);
          r = wg::scene::write_brick(baker, volume, index, brick_blocks, info, nanovdb.value_or(scene.exports.nanovdb), dir, {});
        }
        if (!r.entry) return nb::none();
        nb::dict d = entry_dict(*r.entry);
        d["occupying"] = r.occupying;
        d["memory_bytes"] = r.memory_bytes;
        return d;
      },
      nb::arg("scene"), nb::arg("volume"), nb::arg("index"), nb::arg("brick_blocks"), nb::arg("occupying"), nb::arg("dir"),
      nb::arg("up_axis") = nb::none(), nb::arg("nanovdb") = nb::none(),
      "Bakes and writes one brick (the same bytes as `worldgen build` makes of it); its manifest entry, or None if it is empty.");
  m.def(
      "_write_manifest",
      [](const Scene& scene, size_t volume, int brick_blocks, const nb::list& entries, const std::filesystem::path& dir,
         std::optional<std::string> up_axis) {
        auto in = instances_of(scene);
        if (volume >= in->instances.size()) throw wg::InputError(fmt::format("_write_manifest: no volume {}", volume));
        std::vector<wg::scene::BrickEntry> es;
        for (nb::handle h : entries) {
          const nb::dict d = nb::cast<nb::dict>(h);
          es.push_back({nb::cast<wg::Vec3i>(d["index"]), {nb::cast<wg::Vec3i>(d["blocks_lo"]), nb::cast<wg::Vec3i>(d["blocks_hi"])},
                        nb::cast<std::string>(d["file"]), nb::cast<uint64_t>(d["active_voxels"]), nb::cast<uint64_t>(d["leaf_nodes"]),
                        nb::cast<uint64_t>(d["file_bytes"])});
        }
        const auto info = wg::scene::volume_file_info(in->scene, *in->instances[volume].desc, up_of(scene, up_axis));
        const auto manifest = wg::scene::make_manifest(in->instances[volume], info, brick_blocks, std::move(es));
        wg::write_file_atomic(dir / "bricks.toml", manifest.to_toml());
      },
      nb::arg("scene"), nb::arg("volume"), nb::arg("brick_blocks"), nb::arg("entries"), nb::arg("dir"), nb::arg("up_axis") = nb::none(),
      "Writes DIR/bricks.toml from the bricks' entries (any order).");
  m.def(
      "_move_staged_into",
      [](const std::filesystem::path& staging, const std::filesystem::path& out) { wg::scene::move_staged_into(staging, out); },
      nb::arg("staging"), nb::arg("out"), "Moves a staging folder's outputs into OUT as `worldgen build` does.");
  m.def(
      "_write_terrain_outputs",
      [](const Scene& scene, const std::filesystem::path& dir, std::optional<std::string> up_axis) {
        std::vector<std::string> files;
        nb::gil_scoped_release release;
        auto in = instances_of(scene);
        const wg::io::UpAxis up = up_of(scene, up_axis);
        for (const auto& inst : in->instances)
          wg::scene::write_terrain_outputs(in->scene, inst, up, [&](const std::string& name) {
            files.push_back(name);
            return dir / name;
          });
        return files;
      },
      nb::arg("scene"), nb::arg("dir"), nb::arg("up_axis") = nb::none(), "The terrains' meshes and height maps into DIR; their names.");
}

}  // namespace

void bind_scene(nb::module_& m) {
  bind_bricks(m);
  nb::class_<Scene>(m, "Scene", "A parsed and validated scene (SCENE-FORMAT.md).")
      .def_static(
          "load", [](const std::filesystem::path& p) { return wg::scene::load_scene(p); }, nb::arg("path"),
          "Reads and validates a scene file; raises InputError (file, key path, allowed range) as the command line reports it.")
      .def_static(
          "from_toml", [](const std::string& text, const std::filesystem::path& file) { return wg::scene::parse_scene(text, file); },
          nb::arg("text"), nb::arg("file") = "<string>",
          "From TOML text; `file` names it in messages and resolves relative paths (its folder).")
      .def_static(
          "from_dict", [](const nb::dict& d, const std::string& file) { return from_dict(d, file); }, nb::arg("scene"),
          nb::arg("file") = "<dict>", "From a dict of the scene file's tables (the same keys, validation and messages).")
      .def_prop_ro("file", [](const Scene& s) { return s.file; })
      .def_prop_ro("text", [](const Scene& s) { return s.text; }, "The scene as TOML text.")
      .def_prop_ro("seed", [](const Scene& s) { return s.world.seed; })
      .def_prop_ro(
          "volumes",
          [](const Scene& s) {
            std::vector<std::string> v;
            for (const auto& d : s.volumes) v.push_back(d.name);
            return v;
          },
          "Volume names in file order.")
      .def_prop_ro("materials", &Scene::material_names)
      .def_prop_ro("has_simulation", [](const Scene& s) { return s.simulation.present; })
      .def("__repr__", [](const Scene& s) { return fmt::format("<worldgen.Scene {} ({} volumes)>", s.file.string(), s.volumes.size()); });

  m.def(
      "build",
      [](const Scene& scene, const std::filesystem::path& out_dir, nb::object progress, std::optional<std::string> up_axis,
         std::optional<bool> nanovdb, std::optional<bool> bricks) {
        if (up_axis && *up_axis != "y" && *up_axis != "z")
          throw wg::InputError(fmt::format("up_axis: must be \"y\" or \"z\", got \"{}\"", *up_axis));
        const std::string json = run_hooked<std::string>(progress, [&](const wg::Progress& p) {
          wg::scene::BuildOptions o;
          o.out_dir = out_dir;
          o.up_axis = up_axis;
          o.nanovdb = nanovdb;
          o.bricks = bricks;
          o.progress = p;
          return wg::scene::build(scene, o).to_json();
        });
        return json_loads(json);
      },
      nb::arg("scene"), nb::arg("out_dir"), nb::arg("progress") = nb::none(), nb::kw_only(), nb::arg("up_axis") = nb::none(),
      nb::arg("nanovdb") = nb::none(), nb::arg("bricks") = nb::none(),
      "`worldgen build`: bakes every volume and writes OUT_DIR/<name>.vdb (and terrain meshes, height maps), all or nothing. "
      "up_axis (\"y\" | \"z\") and nanovdb override the scene's [export] table; bricks=True bakes and writes every volume brick by "
      "brick into OUT_DIR/<name>/ (bricks.toml lists them), False refuses above world.memory_budget_mib, None (default) bricks "
      "exactly above it. "
      "progress(stage, fraction) is called on this thread; returning True or Ctrl-C cancels. Returns the build report.");

  nb::class_<PyWorld>(m, "World", "A baked world: every volume's grids in memory.")
      .def_prop_ro(
          "volumes",
          [](const PyWorld& w) {
            std::vector<std::string> v;
            for (const auto& x : w.world->volumes) v.push_back(x->name());
            return v;
          })
      .def(
          "bounds",
          [](const PyWorld& w, const std::string& name) { return volume_named(w, name).lattice().bounds(); }, nb::arg("volume"),
          "The volume's lattice box, m.")
      .def(
          "voxel_size", [](const PyWorld& w, const std::string& name) { return volume_named(w, name).lattice().voxel; }, nb::arg("volume"))
      .def(
          "active_voxels", [](const PyWorld& w, const std::string& name) { return volume_named(w, name).stats().active_voxels; },
          nb::arg("volume"))
      .def(
          "dense",
          [](const PyWorld& w, const std::string& name, std::optional<wg::Vec3i> lo, std::optional<wg::Vec3i> hi) {
            const auto& v = volume_named(w, name);
            const wg::volume::Lattice& L = v.lattice();
            const wg::Vec3i a = lo.value_or(wg::Vec3i(0)), b = hi.value_or(L.dims);
            nb::dict out = dense_crop("dense", name, a, b, w.scene->world.memory_budget_mib, "world.memory_budget_mib",
                                      [&](const wg::Vec3i& d, float* dens, int32_t* type, int32_t* mat) { v.dense(a, d, dens, type, mat); });
            out["bounds"] = wg::Box3d{L.origin + wg::Vec3d(a) * L.voxel, L.origin + wg::Vec3d(b) * L.voxel};
            out["voxel_size"] = L.voxel;
            return out;
          },
          nb::arg("volume"), nb::arg("lo") = nb::none(), nb::arg("hi") = nb::none(),
          "Dense crop of the voxels [lo, hi) (index space, default the whole lattice): a dict of numpy arrays "
          "density (float32), type and material (int32), shaped (z, y, x), and the crop's world bounds.");

  m.def(
      "read_dense",
      [](const std::filesystem::path& path, std::optional<wg::Vec3i> lo, std::optional<wg::Vec3i> hi, uint64_t budget_mib) {
        const uint64_t budget = budget_mib * 1024 * 1024;
        const bool bricked = path.extension() == ".toml";
        std::optional<wg::scene::BrickManifest> manifest;
        std::unique_ptr<wg::io::VdbVolumeFile> file;
        wg::Vec3i a, b;
        double voxel = 0.0;
        {
          nb::gil_scoped_release release;
          if (bricked) {
            manifest = wg::scene::read_brick_manifest(path);
            a = wg::Vec3i(0), b = manifest->lattice.dims, voxel = manifest->lattice.voxel;
          } else {
            file = std::make_unique<wg::io::VdbVolumeFile>(path, budget);
            file->active_box(a, b);
            voxel = file->voxel_size();
          }
        }
        a = lo.value_or(a), b = hi.value_or(b);
        nb::dict out = dense_crop("read_dense", path.string(), a, b, budget_mib, "budget_mib",
                                  [&](const wg::Vec3i& d, float* dens, int32_t* type, int32_t* mat) {
                                    if (bricked) wg::scene::read_bricks_dense(path, a, d, dens, type, mat, budget);
                                    else file->dense(a, d, a, d, dens, type, mat);
                                  });
        out["voxel_size"] = voxel;
        if (manifest) out["bounds"] = wg::Box3d{manifest->lattice.origin + wg::Vec3d(a) * voxel, manifest->lattice.origin + wg::Vec3d(b) * voxel};
        return out;
      },
      nb::arg("path"), nb::arg("lo") = nb::none(), nb::arg("hi") = nb::none(), nb::kw_only(), nb::arg("budget_mib") = 4096,
      "Dense crop [lo, hi) (index space) of a built volume — a .vdb, or a bricked volume's bricks.toml read as one volume "
      "(only the bricks the crop overlaps are opened) — as World.dense gives it: density (float32), type and material (int32) "
      "shaped (z, y, x), index_min, index_max, voxel_size (and bounds, m, for a bricked volume). Default crop: the .vdb's "
      "active voxels, or the bricked volume's whole lattice. Files are read in a child process: a corrupt one raises.");

  m.def(
      "bake",
      [](const Scene& scene, nb::object progress) {
        auto s = std::make_shared<const Scene>(scene);
        auto world = run_hooked<std::shared_ptr<wg::scene::World>>(progress, [&](const wg::Progress& p) {
          return std::make_shared<wg::scene::World>(wg::scene::bake_world(*s, p));
        });
        return PyWorld{s, world};
      },
      nb::arg("scene"), nb::arg("progress") = nb::none(), "Bakes every volume in memory (within world.memory_budget_mib).");
}

}  // namespace wgpy
