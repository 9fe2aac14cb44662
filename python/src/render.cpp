// worldgen.render: a scene through its camera to a numpy array (linear radiance) or a file,
// with progress and cancellation (Ctrl-C) on the calling thread.
#include "common.h"

#include <nanobind/stl/filesystem.h>

#include <worldgen/render/film.h>
#include <worldgen/scene/render_job.h>

namespace wgpy {

void bind_render(nb::module_& m) {
  m.def(
      "render",
      [](const wg::scene::Scene& scene, std::optional<std::filesystem::path> image, std::optional<int> width, std::optional<int> height,
         std::optional<int> spp, std::optional<std::string> integrator, std::optional<double> time, std::optional<uint64_t> seed,
         nb::object progress) -> nb::object {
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
      nb::arg("progress") = nb::none(),
      "`worldgen render`: bakes the scene and renders it through its camera. With `image` (.png or .exr) writes the file "
      "(atomically) and returns the render report; without, returns linear radiance as float32 (height, width, 3), row 0 at "
      "the top. progress(stage, fraction) is called on this thread; returning True cancels (the samples so far are kept); "
      "Ctrl-C raises KeyboardInterrupt.");
}

}  // namespace wgpy
