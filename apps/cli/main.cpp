// worldgen: the command line (SCENE-FORMAT.md "Command line"). Parses arguments and calls
// the library; exit 0 on success, 2 on bad input (message on stderr), 1 on anything else.
#include <csignal>
#include <cstdio>
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <worldgen/core/atomic_file.h>
#include <worldgen/core/error.h>
#include <worldgen/core/message.h>
#include <worldgen/core/parallel.h>
#include <worldgen/io/vdb_io.h>
#include <worldgen/scene/bricks.h>
#include <worldgen/scene/build.h>
#include <worldgen/scene/render_job.h>
#include <worldgen/scene/scene.h>
#include <worldgen/scene/simulate.h>

#include "progress_bar.h"

namespace fs = std::filesystem;

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void on_sigint(int) { g_interrupted = 1; }

// A verb's progress hooks: the bar, Ctrl-C as the cancel request, log lines between bar updates.
template <typename Options>
void attach(Options& opt, wg::cli::ProgressBar& bar, std::FILE* log_to) {
  opt.progress.report = [&bar](std::string_view stage, double f) { bar.update(stage, f); };
  opt.progress.cancelled = [] { return g_interrupted != 0; };
  opt.log = [&bar, log_to](const std::string& line) {
    bar.finish_line();
    fmt::print(log_to, "{}\n", wg::printable(line));
  };
}

int run_build(const fs::path& scene_file, const fs::path& out_dir, const std::string& report, int threads, bool dry_run,
              const std::string& up_axis, bool nanovdb, const std::string& bricks) {
  wg::ThreadLimit limit(threads);
  const wg::scene::Scene scene = wg::scene::load_scene(scene_file);
  if (dry_run) {
    // validate, load inputs, estimate memory: everything but baking and writing
    const auto instances = wg::scene::instantiate(scene, false);
    uint64_t total = 0;
    for (const auto& i : instances) {
      fmt::print("{:<16} {:<12} {} × {} × {} voxels, estimated {:.1f} MiB\n", i.desc->name, i.desc->kind, i.lattice.dims.x,
                 i.lattice.dims.y, i.lattice.dims.z, double(i.estimate.bytes) / (1024.0 * 1024.0));
      total += i.estimate.bytes;
    }
    const bool over = total > scene.world.memory_budget_mib * 1024 * 1024;
    fmt::print("{} is valid: {} volumes, estimated {:.1f} MiB of {} MiB budget{}; nothing written\n", scene_file.string(),
               instances.size(), double(total) / (1024.0 * 1024.0), scene.world.memory_budget_mib,
               over ? " (above it: `build` bakes brick by brick)" : "");
    return 0;
  }
  wg::cli::ProgressBar bar;
  wg::scene::BuildOptions opt;
  opt.out_dir = out_dir;
  if (!up_axis.empty()) opt.up_axis = up_axis;
  if (nanovdb) opt.nanovdb = true;
  if (bricks == "always") opt.bricks = true;
  if (bricks == "never") opt.bricks = false;
  attach(opt, bar, stdout);
  const auto rep = wg::scene::build(scene, opt);
  bar.finish_line();
  if (!report.empty()) wg::write_file_atomic(report, rep.to_json());
  uint64_t voxels = 0;
  for (const auto& v : rep.volumes) voxels += v.active_voxels;
  fmt::print("built {} volumes ({} active voxels) into {} in {:.2f} s\n", rep.volumes.size(), voxels, out_dir.string(), rep.seconds);
  return 0;
}

int run_render(const fs::path& scene_file, wg::scene::RenderOptions opt, const std::string& report, int threads) {
  wg::ThreadLimit limit(threads);
  const wg::scene::Scene scene = wg::scene::load_scene(scene_file);
  wg::cli::ProgressBar bar;
  attach(opt, bar, stderr);
  const auto rep = wg::scene::render(scene, opt);
  bar.finish_line();
  if (!report.empty()) wg::write_file_atomic(report, rep.to_json());
  const double sampling = rep.stats.seconds - rep.stats.cache_seconds;
  fmt::print("{} {} ({} × {}, {} spp{}, {}) in {:.2f} s: {:.2f} s bake, {:.2f} s {}, {:.2f} s sampling; {} rays traced, {:.2f} M rays/s\n",
             rep.stats.interrupted ? "interrupted: wrote" : "wrote", opt.image.string(), rep.width, rep.height, rep.spp,
             rep.stats.interrupted || rep.spp < rep.spp_asked ? fmt::format(" of {}", rep.spp_asked) : std::string(), rep.integrator,
             rep.seconds, rep.bake_seconds, rep.stats.cache_seconds, rep.integrator == "raycast" ? "light cache" : "majorants", sampling,
             rep.rays(), sampling > 0 ? double(rep.rays()) / sampling * 1e-6 : 0.0);
  return rep.stats.interrupted ? 1 : 0;
}

int run_simulate(const fs::path& scene_file, wg::scene::SimulateOptions opt, const std::string& report, int threads) {
  wg::ThreadLimit limit(threads);
  const wg::scene::Scene scene = wg::scene::load_scene(scene_file);
  wg::cli::ProgressBar bar;
  attach(opt, bar, stderr);
  wg::scene::SimulateReport rep;
  try {
    rep = wg::scene::simulate(scene, opt);
  } catch (const wg::Cancelled&) {
    bar.finish_line();
    fmt::print(stderr, "\nworldgen: interrupted; {} holds the frames written so far — run the same command again to resume\n",
               opt.out_dir.string());
    return 1;
  }
  bar.finish_line();
  if (!report.empty()) wg::write_file_atomic(report, rep.to_json());
  const double minutes = rep.simulated_seconds / 60.0;
  fmt::print("simulated frames {}–{} ({} × {} × {} cells, {} steps, {} s) into {} in {:.2f} s: {:.2f} s per simulated minute, "
             "{:.2f} M cell updates/s\n",
             rep.first_frame, rep.last_frame, rep.nx, rep.ny, rep.nz, rep.steps, rep.simulated_seconds, opt.out_dir.string(), rep.seconds,
             minutes > 0 ? rep.step_seconds / minutes : 0.0, rep.cell_updates_per_second() * 1e-6);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"World Generator: natural environments as sparse voxel volumes mixed with geometry", "worldgen"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "worldgen 0.1.0");

  fs::path scene_file, out_dir, vdb_file;
  std::string report;
  int threads = 0;
  auto* build = app.add_subcommand("build", "Bake every volume of a scene into DIR/<name>.vdb (and terrain meshes)");
  build->add_option("scene", scene_file, "Scene file (TOML)")->required()->check(CLI::ExistingFile);
  build->add_option("--out", out_dir, "Output folder (created if missing)")->required();
  build->add_option("--report", report, "Write a JSON report: per volume its active voxels, memory and seconds");
  build->add_option("--threads", threads, "Worker threads (0 = all cores)")->check(CLI::Range(0, 4096));
  bool dry_run = false;
  build->add_flag("--dry-run", dry_run, "Validate the scene, load its inputs and estimate memory; bake and write nothing");
  std::string up_axis;
  bool nanovdb = false;
  build->add_option("--up-axis", up_axis, "Up axis of the written .vdb, .nvdb, .ply and .obj (overrides export.up_axis): y | z (Blender)")
      ->check(CLI::IsMember({"y", "z"}));
  build->add_flag("--nanovdb", nanovdb, "Also write DIR/<name>.nvdb (NanoVDB) beside each .vdb (as export.nanovdb = true)");
  std::string bricks = "auto";
  build->add_option("--bricks", bricks,
                    "auto: bake and write DIR/<name>/ brick by brick (bricks.toml lists them) when the volumes' estimate exceeds "
                    "world.memory_budget_mib, else whole; always; never (refuse above the budget)")
      ->check(CLI::IsMember({"auto", "always", "never"}));

  auto* render = app.add_subcommand("render", "Render a scene (baking its volumes) to a PNG (sRGB) or EXR (linear) image");
  fs::path render_scene;
  wg::scene::RenderOptions ropt;
  std::string integrator, render_report;
  int spp = 0, width = 0, height = 0, render_threads = 0;
  uint64_t seed = 0;
  render->add_option("scene", render_scene, "Scene file (TOML)")->required()->check(CLI::ExistingFile);
  render->add_option("-o,--output", ropt.image, "Output image, .png or .exr")->required();
  auto* integrator_opt = render->add_option("--integrator", integrator, "raycast (the paper's hybrid ray tracer) | volpath");
  auto* spp_opt = render->add_option("--spp", spp, "Samples per pixel (overrides render.spp); with --time, the most");
  double time_s = 0.0;
  auto* time_opt = render->add_option("--time", time_s, "Seconds of sampling: refine until then (overrides render.time)");
  auto* width_opt = render->add_option("--width", width, "Image width (overrides camera.width)");
  auto* height_opt = render->add_option("--height", height, "Image height (overrides camera.height)");
  render->add_option("--threads", render_threads, "Worker threads (0 = all cores)")->check(CLI::Range(0, 4096));
  auto* seed_opt = render->add_option("--seed", seed, "Sampler seed (overrides world.seed)");
  render->add_option("--aov", ropt.aovs, "Extra images: depth, transmittance (IMAGE_<aov>.exr)")->delimiter(',');
  render->add_option("--report", render_report, "Write a JSON report: seconds, spp, rays");

  auto* simulate = app.add_subcommand("simulate", "Run the scene's weather ([simulation], air_mass volumes): frames of .vdb, rain .ply, "
                                                  "precipitation maps; resumes from DIR's last frame");
  fs::path sim_scene;
  wg::scene::SimulateOptions sopt;
  std::string sim_report;
  int sim_threads = 0, sim_frames = 0, sim_width = 0, sim_height = 0, sim_spp = 0;
  double sim_duration = 0;
  simulate->add_option("scene", sim_scene, "Scene file (TOML) with a [simulation] table")->required()->check(CLI::ExistingFile);
  simulate->add_option("--out", sopt.out_dir, "Output folder (created if missing)")->required();
  auto* frames_opt = simulate->add_option("--frames", sim_frames, "Frames to reach (after the initial frame 0); overrides the duration")
                         ->check(CLI::Range(0, 1000000));
  auto* duration_opt = simulate->add_option("--duration", sim_duration, "Simulated seconds (overrides simulation.duration)")
                           ->check(CLI::Range(1e-6, 1e9));
  frames_opt->excludes(duration_opt);
  simulate->add_option("--threads", sim_threads, "Worker threads (0 = all cores)")->check(CLI::Range(0, 4096));
  simulate->add_flag("--render", sopt.render, "Render every frame through the scene's camera to DIR/frame_NNNN.png");
  simulate->add_option("--render-every", sopt.render_every, "With --render: only frames 0, N, 2N …")->check(CLI::Range(1, 1000000));
  auto* sw_opt = simulate->add_option("--width", sim_width, "With --render: image width")->check(CLI::Range(1, 16384));
  auto* sh_opt = simulate->add_option("--height", sim_height, "With --render: image height")->check(CLI::Range(1, 16384));
  auto* ss_opt = simulate->add_option("--spp", sim_spp, "With --render: samples per pixel")->check(CLI::Range(1, 65536));
  simulate->add_flag("--restart", sopt.restart, "Start from the scene even where DIR holds a saved state");
  simulate->add_option("--report", sim_report, "Write a JSON report: grid, steps, seconds per simulated minute, cell updates/s");

  auto* info = app.add_subcommand("info", "Describe a .vdb file (grids, voxel counts, transforms, metadata) or a bricked volume's bricks.toml");
  info->add_option("file", vdb_file, "OpenVDB file, or DIR/<name>/bricks.toml")->required()->check(CLI::ExistingFile);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  std::signal(SIGINT, on_sigint);
  try {
    if (*build) return run_build(scene_file, out_dir, report, threads, dry_run, up_axis, nanovdb, bricks);
    if (*render) {
      if (*integrator_opt) ropt.integrator = integrator;
      if (*spp_opt) ropt.spp = spp;
      if (*time_opt) ropt.time = time_s;
      if (*width_opt) ropt.width = width;
      if (*height_opt) ropt.height = height;
      if (*seed_opt) ropt.seed = seed;
      return run_render(render_scene, ropt, render_report, render_threads);
    }
    if (*simulate) {
      if (*frames_opt) sopt.frames = sim_frames;
      if (*duration_opt) sopt.duration = sim_duration;
      if (*sw_opt) sopt.width = sim_width;
      if (*sh_opt) sopt.height = sim_height;
      if (*ss_opt) sopt.spp = sim_spp;
      return run_simulate(sim_scene, sopt, sim_report, sim_threads);
    }
    if (*info) {
      fmt::print("{}", vdb_file.extension() == ".toml" ? wg::scene::describe_bricks(vdb_file) : wg::io::describe_vdb(vdb_file));
      return 0;
    }
  } catch (const wg::Cancelled&) {
    fmt::print(stderr, "\nworldgen: interrupted; nothing was written\n");
    return 1;
  } catch (const wg::InputError& e) {
    fmt::print(stderr, "\nworldgen: error: {}\n", wg::printable(e.what()));
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "\nworldgen: internal error: {}\n", wg::printable(e.what()));
    return 1;
  }
  return 1;
}
