// worldgen.render: a scene through its camera to a numpy array (linear radiance) or a file,
// with progress and cancellation (Ctrl-C) on the calling thread.
#include "common.h"

#include <nanobind/stl/filesystem.h>
#include <nanobind/stl/tuple.h>

#include <chrono>
#include <memory>
#include <mutex>

#include <fmt/ranges.h>

#include <worldgen/render/film.h>
#include <worldgen/scene/render_job.h>

namespace wgpy {

namespace {

wg::render::PixelWindow to_window(const std::tuple<int, int, int, int>& w) {
  return {std::get<0>(w), std::get<1>(w), std::get<2>(w), std::get<3>(w)};
}

// The last render session this process prepared (worldgen.dask sends a worker many windows
// of one render: the bake, the render scene and the caches are made once)
struct CachedSession {
  std::string key;
  std::shared_ptr<const wg::scene::RenderSession> session;
};

std::mutex& session_mutex() {
  static std::mutex m;
  return m;
}
CachedSession& session_cache() {
  static CachedSession c;
  return c;
}

std::shared_ptr<const wg::scene::RenderSession> session_for(const wg::scene::Scene& scene, const wg::scene::RenderOptions& o,
                                                            const std::string& options_key) {
  const std::string key = scene.file.string() + '\0' + scene.text + '\0' + options_key;
  std::lock_guard lock(session_mutex());
  CachedSession& cache = session_cache();
  if (cache.key == key && cache.session) return cache.session;
  cache.session.reset();  // the old world's memory first
  cache.session = std::make_shared<const wg::scene::RenderSession>(scene, o);
  cache.key = key;
  return cache.session;
}

bool release_session() {
  std::shared_ptr<const wg::scene::RenderSession> old;
  {
    std::lock_guard lock(session_mutex());
    old = std::move(session_cache().session);
    session_cache().key.clear();
  }
  return bool(old);
}

// one of a film's buffers as a (height, width[, channels]) array, or None where it is empty
nb::object film_array(std::vector<float>&& v, size_t height, size_t width, size_t channels) {
  if (v.empty()) return nb::none();
  if (channels == 1) return nb::cast(to_numpy(std::move(v), {height, width}));
  return nb::cast(to_numpy(std::move(v), {height, width, channels}));
}

}  // namespace

void bind_render(nb::module_& m) {
  m.def(
      "render",
      [](const wg::scene::Scene& scene, std::optional<std::filesystem::path> image, std::optional<int> width, std::optional<int> height,
         std::optional<int> spp, std::optional<std::string> integrator, std::optional<double> time, std::optional<uint64_t> seed,
         std::optional<std::tuple<int, int, int, int>> window, nb::object progress) -> nb::object {
        wg::render::Film film;
        wg::scene::RenderOptions o;
        if (image) o.image = *image;
        else o.film_out = &film;
        o.width = width;
        o.height = height;
        o.spp = spp;
        o.integrator = integrator;
        o.time = time;
        o.seed = seed;
        if (window) o.window = to_window(*window);
        const std::string json = run_hooked<std::string>(progress, [&](const wg::Progress& p) {
          o.progress = p;
          return wg::scene::render(scene, o).to_json();
        });
        if (image) return nb::module_::import_("json").attr("loads")(json);
        const size_t h = size_t(film.height), w = size_t(film.width);
        return nb::cast(to_numpy(std::move(film.rgb), {h, w, size_t(3)}));
      },
      nb::arg("scene"), nb::arg("image") = nb::none(), nb::kw_only(), nb::arg("width") = nb::none(), nb::arg("height") = nb::none(),
      nb::arg("spp") = nb::none(), nb::arg("integrator") = nb::none(), nb::arg("time") = nb::none(), nb::arg("seed") = nb::none(),
      nb::arg("window") = nb::none(), nb::arg("progress") = nb::none(),
      "`worldgen render`: bakes the scene and renders it through its camera. With `image` (.png or .exr) writes the file "
      "(atomically) and returns the render report; without, returns linear radiance as float32 (height, width, 3), row 0 at "
      "the top. window=(x0, y0, x1, y1) renders only those pixels of the image (columns [x0, x1), rows [y0, y1)), each "
      "exactly as in the whole render. progress(stage, fraction) is called on this thread; returning True cancels (the samples so far are kept); "
      "Ctrl-C raises KeyboardInterrupt.");
  // the pieces of a render in windows, for worldgen.dask
  m.def(
      "_render_window",
      [](const wg::scene::Scene& scene, std::tuple<int, int, int, int> window, std::optional<int> width, std::optional<int> height,
         std::optional<int> spp, std::optional<std::string> integrator, std::optional<uint64_t> seed, std::vector<std::string> aovs) {
        wg::render::Film film;
        wg::render::RenderStats stats;
        double prepare_seconds = 0;
        {
          nb::gil_scoped_release release;
          wg::scene::RenderOptions o;
          o.width = width;
          o.height = height;
          o.spp = spp;
          if (spp) o.time = 0.0;  // samples asked: no time limit (the scene's would make the tiles differ)
          o.integrator = integrator;
          o.seed = seed;
          o.aovs = aovs;
          const std::string key = fmt::format("{}|{}|{}|{}|{}|{}", width.value_or(-1), height.value_or(-1), spp.value_or(-1),
                                              integrator.value_or(""), seed ? std::to_string(*seed) : "", fmt::join(aovs, ","));
          const auto t0 = std::chrono::steady_clock::now();
          const auto session = session_for(scene, o, key);
          prepare_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          film = session->render(to_window(window), stats);
        }
        nb::dict d;
        d["window"] = window;
        d["spp"] = film.spp;
        d["rays"] = stats.rays();
        d["seconds"] = stats.seconds;
        d["prepare_seconds"] = prepare_seconds;
        const size_t h = size_t(film.height), w = size_t(film.width);
        d["rgb"] = film_array(std::move(film.rgb), h, w, 3);
        d["depth"] = film_array(std::move(film.depth), h, w, 1);
        d["transmittance"] = film_array(std::move(film.transmittance), h, w, 1);
        return d;
      },
      nb::arg("scene"), nb::arg("window"), nb::arg("width") = nb::none(), nb::arg("height") = nb::none(), nb::arg("spp") = nb::none(),
      nb::arg("integrator") = nb::none(), nb::arg("seed") = nb::none(), nb::arg("aovs") = std::vector<std::string>{},
      "One window (x0, y0, x1, y1) of the scene's render, this process baking and preparing the scene once for every window "
      "of the same render: {'rgb': (h, w, 3), 'depth', 'transmittance': (h, w) or None, 'spp', 'rays', 'seconds', 'prepare_seconds'}.");
  m.def(
      "_release_render_session",
      [] {
        nb::gil_scoped_release release;
        return release_session();
      },
      "Frees this process's prepared render (its baked world and caches); True if there was one.");
  m.def(
      "_check_render_options",
      [](const wg::scene::Scene& scene, std::optional<std::filesystem::path> image, std::optional<int> width, std::optional<int> height,
         std::optional<int> spp, std::optional<std::string> integrator, std::vector<std::string> aovs) {
        wg::scene::RenderOptions o;
        wg::render::Film unused;
        if (image) o.image = *image;
        else o.film_out = &unused;
        o.width = width;
        o.height = height;
        o.spp = spp;
        o.integrator = integrator;
        o.aovs = aovs;
        const wg::scene::RenderChecked k = wg::scene::check_render_options(scene, o);
        return std::make_tuple(k.width, k.height, k.spp, k.time_limit);
      },
      nb::arg("scene"), nb::arg("image") = nb::none(), nb::arg("width") = nb::none(), nb::arg("height") = nb::none(), nb::arg("spp") = nb::none(),
      nb::arg("integrator") = nb::none(), nb::arg("aovs") = std::vector<std::string>{},
      "Checks render options as `worldgen render` does, baking nothing: (width, height, spp, time limit).");
  m.def(
      "_write_render_outputs",
      [](const wg::scene::Scene& scene, const std::filesystem::path& image, In<float> rgb, std::optional<In<float>> depth,
         std::optional<In<float>> transmittance, int spp) {
        if (rgb.ndim() != 3 || rgb.shape(2) != 3) throw nb::value_error("_write_render_outputs: rgb must be (height, width, 3)");
        wg::render::Film f;
        f.height = int(rgb.shape(0));
        f.width = int(rgb.shape(1));
        f.spp = spp;
        f.rgb.assign(rgb.data(), rgb.data() + rgb.size());
        if (depth) f.depth.assign(depth->data(), depth->data() + depth->size());
        if (transmittance) f.transmittance.assign(transmittance->data(), transmittance->data() + transmittance->size());
        std::optional<double> ev;
        std::vector<std::string> files;
        {
          nb::gil_scoped_release release;
          files = wg::scene::write_render_outputs(scene, image, f, &ev);
        }
        nb::dict d;
        d["files"] = files;
        d["exposure_ev"] = ev ? nb::cast(*ev) : nb::none();
        return d;
      },
      nb::arg("scene"), nb::arg("image"), nb::arg("rgb"), nb::arg("depth") = nb::none(), nb::arg("transmittance") = nb::none(),
      nb::arg("spp") = 0, "Writes an assembled film as `worldgen render` writes its own: {'files', 'exposure_ev'}.");
}

}  // namespace wgpy
