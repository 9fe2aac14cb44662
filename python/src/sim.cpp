// worldgen.simulate (the weather model over a scene, frame by frame, resumable) and the
// thermodynamics of SPEC §7a at chosen states.
#include "common.h"

#include <nanobind/stl/filesystem.h>

#include <worldgen/scene/simulate.h>
#include <worldgen/sim/thermo.h>

namespace wgpy {

void bind_sim(nb::module_& m) {
  m.def(
      "simulate",
      [](const wg::scene::Scene& scene, const std::filesystem::path& out_dir, std::optional<int> frames, std::optional<double> duration,
         bool render, int render_every, bool restart, nb::object progress) {
        wg::scene::SimulateOptions o;
        o.out_dir = out_dir;
        o.frames = frames;
        o.duration = duration;
        o.render = render;
        o.render_every = render_every;
        o.restart = restart;
        const std::string json = run_hooked<std::string>(progress, [&](const wg::Progress& p) {
          o.progress = p;
          return wg::scene::simulate(scene, o).to_json();
        });
        return nb::module_::import_("json").attr("loads")(json);
      },
      nb::arg("scene"), nb::arg("out_dir"), nb::kw_only(), nb::arg("frames") = nb::none(), nb::arg("duration") = nb::none(),
      nb::arg("render") = false, nb::arg("render_every") = 1, nb::arg("restart") = false, nb::arg("progress") = nb::none(),
      "`worldgen simulate`: runs the scene's weather to `frames` frames after the initial one (or `duration` seconds), "
      "writing OUT_DIR/frame_NNNN.vdb, rain_NNNN.ply, frame_NNNN.json, precipitation maps and simulation.state. A later "
      "call with more frames resumes from the state: stepping frame by frame is a loop over `frames`. Returns the run's report.");

  m.def(
      "render_frame",
      [](const wg::scene::Scene& scene, const std::filesystem::path& dir, int frame, std::optional<std::filesystem::path> image,
         std::optional<int> width, std::optional<int> height, std::optional<int> spp, nb::object progress) {
        wg::scene::RenderOptions o;
        if (image) o.image = *image;
        o.width = width;
        o.height = height;
        o.spp = spp;
        const std::string json = run_hooked<std::string>(progress, [&](const wg::Progress& p) {
          o.progress = p;
          return wg::scene::render_simulation_frame(scene, dir, frame, o).to_json();
        });
        return nb::module_::import_("json").attr("loads")(json);
      },
      nb::arg("scene"), nb::arg("dir"), nb::arg("frame"), nb::kw_only(), nb::arg("image") = nb::none(), nb::arg("width") = nb::none(),
      nb::arg("height") = nb::none(), nb::arg("spp") = nb::none(), nb::arg("progress") = nb::none(),
      "Renders frame `frame` of the simulation in DIR from its files (frame_NNNN.vdb, rain_NNNN.ply) to `image` (default "
      "DIR/frame_NNNN.png): the bytes `worldgen simulate --render` writes for that frame, with the same overrides. y-up "
      "exports only. Returns the render report.");

  nb::module_ t = m.def_submodule("thermo", "SPEC §7a's thermodynamics and warm-rain microphysics at chosen states (SI units)");
  t.def("saturation_mixing_ratio", &wg::sim::saturation_mixing_ratio, nb::arg("T"), nb::arg("p"),
        "q_vs = (3.8 / p[hPa]) exp(17.27 (T − 273) / (T − 36)); T in K, p in Pa.");
  t.def(
      "saturation_adjustment",
      [](double T, double qv, double qc, double p) {
        const auto a = wg::sim::saturation_adjustment(T, qv, qc, p);
        return nb::make_tuple(a.T, a.qv, a.qc);
      },
      nb::arg("T"), nb::arg("qv"), nb::arg("qc"), nb::arg("p"), "Condenses or evaporates to saturation at fixed p: (T, q_v, q_c).");
  t.def("kessler_rain_production", &wg::sim::kessler_rain_production, nb::arg("qc"), nb::arg("qr"));
  t.def("rain_terminal_velocity", &wg::sim::rain_terminal_velocity, nb::arg("rho"), nb::arg("qr"), nb::arg("rho_surface"));
  t.def("marshall_palmer_lambda", &wg::sim::marshall_palmer_lambda, nb::arg("rain_rate_mm_h"));
}

}  // namespace wgpy
