#include <worldgen/scene/render_job.h>

#include <chrono>
#include <cmath>

#include <worldgen/core/atomic_file.h>
#include <worldgen/core/error.h>
#include <worldgen/core/json.h>
#include <worldgen/io/image_io.h>
#include <worldgen/io/mesh_io.h>
#include <worldgen/render/integrator.h>
#include <worldgen/render/tonemap.h>

namespace wg::scene {

namespace fs = std::filesystem;

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Vec3f f3(const Vec3d& v) { return Vec3f(v); }

render::Material to_render(const MaterialDesc& m) {
  render::Material r;
  r.color = f3(m.color);
  r.kd = float(m.kd);
  r.ks = float(m.ks);
  r.shininess = float(m.shininess);
  r.kr = float(m.kr);
  r.kt = float(m.kt);
  r.ior = float(m.ior);
  r.sigma_s = f3(m.sigma_s);
  r.sigma_a = f3(m.sigma_a);
  r.g = float(m.phase_g);
  r.emission = f3(m.emission);
  return r;
}

}  // namespace

std::string RenderReport::to_json() const {
  return fmt::format(
      "{{\n  \"scene\": \"{}\",\n  \"image\": \"{}\",\n  \"integrator\": \"{}\",\n  \"width\": {},\n  \"height\": {},\n"
      "  \"spp\": {},\n  \"spp_asked\": {},\n  \"time_limit\": {:.3f},\n  \"interrupted\": {},\n  \"passes\": {},\n"
      "  \"seconds\": {:.3f},\n  \"bake_seconds\": {:.3f},\n  \"setup_seconds\": {:.3f},\n"
      "  \"render_seconds\": {:.3f},\n  \"light_cache_seconds\": {:.3f},\n  \"rays\": {},\n  \"rays_per_second\": {:.0f},\n"
      "  \"camera_rays\": {},\n  \"shadow_rays\": {},\n  \"secondary_rays\": {},\n  \"light_cache_rays\": {},\n"
      "  \"volume_march_seconds\": {:.3f},\n  \"geometry_seconds\": {:.3f},\n  \"scatter_events\": {},\n  \"surface_events\": {},\n"
      "  \"tracking_steps\": {},\n  \"null_collisions\": {},\n  \"majorant_tightness\": {:.4f},\n  \"majorant_segments\": {},\n  \"render_memory_bytes\": {},\n  \"exposure_ev\": {}\n}}\n",
      json_escape(scene), json_escape(image), integrator, width, height, spp, spp_asked, time_limit, stats.interrupted ? "true" : "false", stats.passes, seconds,
      bake_seconds, setup_seconds, stats.seconds, stats.cache_seconds, rays(), rays_per_second(), stats.camera_rays, stats.shadow_rays,
      stats.secondary_rays, stats.cache_rays, stats.volume_seconds, stats.geometry_seconds, stats.scatter_events, stats.surface_events,
      stats.tracking_steps, stats.null_collisions,
      stats.tracking_steps > 0 ? stats.tightness_sum / double(stats.tracking_steps) : 0.0, stats.majorant_segments, stats.memory_bytes,
      exposure_ev ? fmt::format("{:.4f}", *exposure_ev) : std::string("null"));
}

render::RenderScene make_render_scene(const Scene& scene, const World& world) {
  render::RenderScene rs;
  const auto& c = scene.camera;
  rs.camera = {f3(c.position), f3(c.look_at), f3(c.up), float(c.fov), c.width, c.height};
  const SkyDesc& sd = scene.sky;
  if (sd.model == "physical") {
    render::PhysicalSky p;
    p.turbidity = float(sd.turbidity);
    p.ground_albedo = f3(sd.ground_albedo);
    p.sun_direction = normalize(f3(sd.sun_direction));
    p.sun_scale = float(sd.sun_scale);
    p.sky_scale = float(sd.sky_scale);
    rs.sky = render::Sky(p);
  } else {
    rs.sky = render::Sky(f3(sd.zenith), f3(sd.horizon));
  }
  // the air: its ceiling defaults to above the scene's highest point (volumes, finite objects, camera)
  if (scene.atmosphere.enabled) {
    const AtmosphereDesc& a = scene.atmosphere;
    render::Atmosphere& air = rs.atmosphere;
    air.enabled = true;
    air.rayleigh = air.rayleigh * float(a.density);
    air.mie_scattering *= float(a.haze);
    air.mie_extinction *= float(a.haze);
    air.sea_level = float(a.sea_level);
    double top = c.position.y, bottom = std::min(c.position.y, a.sea_level);
    for (const auto& v : scene.volumes) {
      top = std::max(top, v.box.hi.y);
      bottom = std::min(bottom, v.box.lo.y);
    }
    for (const auto& o : scene.objects) {
      if (o.shape == "sphere") {
        top = std::max(top, o.center.y + o.radius);
        bottom = std::min(bottom, o.center.y - o.radius);
      } else if (o.shape == "box") {
        top = std::max(top, o.box.hi.y);
        bottom = std::min(bottom, o.box.lo.y);
      } else if (o.shape == "plane") {
        bottom = std::min(bottom, o.point.y);
      }
    }
    air.bottom = float(bottom);
    // 5 km above the scene's highest point: rays just above the horizon then cross as much air
    // as rays just below it (no seam at the horizon), and the sky model's own air is counted
    // twice only along that margin (docs/decisions.md)
    air.top = float(a.top.value_or(top + 5000.0));
  }
  for (const auto& l : scene.lights) {
    render::Light r;
    if (l.kind == "sun") {
      r.kind = render::Light::Kind::Sun;
      r.direction = normalize(f3(l.direction));
      r.power = l.from_sky ? rs.sky.sun_irradiance() : f3(l.irradiance);
      if (l.from_sky && render::is_black(r.power)) continue;  // the sun is down
      // a sun's irradiance is what reaches sea level in the open: above the air's ceiling it is
      // brighter by the air between (decisions.md), at most 10⁴× for a sun on the horizon
      if (rs.atmosphere.enabled) {
        const Vec3f base(0.0f, std::min(rs.atmosphere.sea_level, rs.atmosphere.top), 0.0f);
        const render::Rgb T = rs.atmosphere.transmittance(base, r.direction, 0.0f, 1e30f);
        r.power = r.power / max(T, render::Rgb(1e-4f));
      }
    } else {
      r.kind = render::Light::Kind::Point;
      r.position = f3(l.position);
      r.power = f3(l.intensity);
    }
    rs.lights.push_back(r);
  }
  for (const auto& m : scene.materials) rs.materials.push_back(to_render(m));
  for (const auto& v : world.volumes) rs.volumes.push_back(std::make_unique<volume::RenderVolume>(*v));
  rs.geometry = std::make_unique<geometry::GeometryScene>();
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectDesc& o = scene.objects[i];
    if (o.shape == "sphere") rs.geometry->add_sphere(f3(o.center), float(o.radius), o.material);
    else if (o.shape == "plane") rs.geometry->add_plane(f3(o.point), f3(o.normal), o.material);
    else if (o.shape == "box") rs.geometry->add_box({f3(o.box.lo), f3(o.box.hi)}, o.material);
    else if (o.shape == "mesh") {
      try {
        auto mesh = io::read_mesh(o.file);
        if (rs.atmosphere.enabled)
          for (const auto& q : mesh.positions) {
            if (!scene.atmosphere.top) rs.atmosphere.top = std::max(rs.atmosphere.top, q.y + 5000.0f);
            rs.atmosphere.bottom = std::min(rs.atmosphere.bottom, q.y);
          }
        rs.geometry->add_mesh(std::move(mesh), o.material);
      } catch (const InputError& e) {
        throw KeyError(scene.file.string(), fmt::format("object[{}].file", i), e.what());
      }
    } else {
      for (const auto& inst : world.instances)
        if (inst.desc->name == o.terrain && inst.terrain) {
          const double texel = std::min(inst.terrain->texel_size_x(), inst.terrain->texel_size_z());
          rs.geometry->add_mesh(inst.terrain->mesh(std::min(inst.desc->voxel_size, texel)), o.material);
        }
    }
  }
  rs.geometry->commit();
  return rs;
}

namespace {

// What a render needs before sampling: the options checked (exit-2 errors name the option),
// the world baked and its render scene made within the budget, the settings filled in.
struct Prepared {
  World world;
  render::RenderScene rs;
  render::RenderSettings set;
  RenderReport rep;
};

// A window of a w × h image: not empty, inside the image
void check_window(const render::PixelWindow& win, int w, int h) {
  if (win.x0 < 0 || win.y0 < 0 || win.x1 > w || win.y1 > h || win.empty())
    throw InputError(fmt::format("window: (x0, y0, x1, y1) = ({}, {}, {}, {}) must satisfy 0 ≤ x0 < x1 ≤ {} and 0 ≤ y0 < y1 ≤ {} "
                                 "(the image's width and height)", win.x0, win.y0, win.x1, win.y1, w, h));
}

}  // namespace

RenderChecked check_render_options(const Scene& scene, const RenderOptions& opt) {
  RenderChecked k;
  const std::string file = scene.file.string();
  // the options first: nothing is baked for a bad command line
  const bool to_file = !opt.image.empty() || !opt.film_out;
  const auto ext = opt.image.extension().string();
  if (to_file && ext != ".png" && ext != ".exr")
    throw InputError(fmt::format("-o {}: the image must end in .png (sRGB) or .exr (linear)", opt.image.string()));
  if (to_file && !opt.image.parent_path().empty() && !fs::is_directory(opt.image.parent_path()))
    throw InputError(fmt::format("-o {}: no such folder: {}", opt.image.string(), opt.image.parent_path().string()));
  k.integrator = opt.integrator.value_or(scene.render.integrator);
  if (k.integrator != "raycast" && k.integrator != "volpath")
    throw InputError(fmt::format("--integrator: must be \"raycast\" or \"volpath\", got \"{}\"", k.integrator));
  k.time_limit = opt.time.value_or(scene.render.time);
  if (!(k.time_limit >= 0.0 && k.time_limit <= 1e7))
    throw InputError(fmt::format("--time: must be a number of seconds in [0, 1e7] (0 = no limit), got {}", k.time_limit));
  // with a time limit and no sample count asked, the time decides
  k.spp = opt.spp.value_or(k.time_limit > 0 && !opt.spp ? 65536 : scene.render.spp);
  if (k.spp < 1 || k.spp > 65536) throw InputError(fmt::format("--spp: must be in [1, 65536], got {}", k.spp));
  for (auto [name, v] : {std::pair{"--width", opt.width}, std::pair{"--height", opt.height}})
    if (v && (*v < 1 || *v > 16384)) throw InputError(fmt::format("{}: must be in [1, 16384], got {}", name, *v));
  for (const auto& a : opt.aovs)
    if (a != "depth" && a != "transmittance") throw InputError(fmt::format("--aov: must be \"depth\" or \"transmittance\", got \"{}\"", a));
  k.width = opt.width.value_or(scene.camera.width);
  k.height = opt.height.value_or(scene.camera.height);
  const int w = k.width, h = k.height;
  if (opt.window) check_window(*opt.window, w, h);
  // the film against the memory budget before anything is baked
  k.aov_depth = std::find(opt.aovs.begin(), opt.aovs.end(), "depth") != opt.aovs.end();
  k.aov_transmittance = std::find(opt.aovs.begin(), opt.aovs.end(), "transmittance") != opt.aovs.end();
  const int fw = opt.window ? opt.window->width() : w, fh = opt.window ? opt.window->height() : h;
  if (render::film_bytes(fw, fh, k.aov_depth, k.aov_transmittance) > scene.world.memory_budget_mib * 1024 * 1024)
    throw BudgetError(fmt::format("{}: camera.width × camera.height: a {} × {} film needs {:.0f} MiB, above world.memory_budget_mib ({} MiB)",
                                  file, fw, fh, double(render::film_bytes(fw, fh, k.aov_depth, k.aov_transmittance)) / 1048576.0,
                                  scene.world.memory_budget_mib));
  return k;
}

namespace {

std::unique_ptr<Prepared> prepare(const Scene& scene, const RenderOptions& opt, std::chrono::steady_clock::time_point t0) {
  const std::string file = scene.file.string();
  const RenderChecked k = check_render_options(scene, opt);
  const std::string& integrator = k.integrator;
  const double time_limit = k.time_limit;
  const int spp = k.spp;
  const bool aov_depth = k.aov_depth, aov_trans = k.aov_transmittance;
  const int fw = opt.window ? opt.window->width() : k.width, fh = opt.window ? opt.window->height() : k.height;
  if (scene.lights.empty() && scene.sky.model == "gradient" && scene.sky.zenith == Vec3d(0.0) && scene.sky.horizon == Vec3d(0.0) && opt.log)
    opt.log("warning: the scene has no light and a black sky: the image will be black");
  const uint64_t budget = scene.world.memory_budget_mib * 1024 * 1024;
  const std::string budget_label = fmt::format("{}: world.memory_budget_mib ({} MiB)", file, scene.world.memory_budget_mib);

  auto p = std::make_unique<Prepared>();
  RenderReport& rep = p->rep;
  rep.scene = file;
  rep.image = opt.image.string();
  rep.integrator = integrator;
  rep.spp_asked = spp;
  rep.time_limit = time_limit;
  if (scene.sky.model == "physical" && opt.log)
    opt.log(fmt::format("{}: the sun at elevation {:.2f}°, azimuth {:.2f}°{}", file, scene.sky.sun_elevation, scene.sky.sun_azimuth,
                        scene.sky.sun_elevation < 0 ? " (below the horizon: no sun, a twilight sky)" : ""));
  p->world = bake_world(scene, opt.progress);
  rep.bake_seconds = since(t0);

  // the baked grids and their NanoVDB copies against the budget, before converting
  uint64_t used = 0;
  std::string parts;
  for (size_t i = 0; i < p->world.volumes.size(); ++i) {
    const auto& v = *p->world.volumes[i];
    const uint64_t baked = v.stats().memory_bytes, copy = volume::RenderVolume::estimate_bytes(v);
    used += baked + copy;
    parts += fmt::format("\n  {}: {:.1f} MiB baked + {:.1f} MiB as NanoVDB", p->world.instances[i].desc->name, double(baked) / 1048576.0,
                         double(copy) / 1048576.0);
  }
  if (used > budget) {
    // as the build's estimate: voxels grow with the cube of 1 / voxel_size at most
    const double factor = std::ceil(std::cbrt(double(used) / double(budget)) * 20.0) / 20.0;
    throw BudgetError(fmt::format("{}: `render` holds every volume in memory, baked and as NanoVDB: {:.1f} MiB, above the budget; raise "
                                  "the budget, or coarsen every voxel_size by {:.2f}× (the volumes then fit; the light cache or majorants and the film "
                                  "come on top):{}",
                                  budget_label, double(used) / 1048576.0, factor, parts));
  }
  const auto t1 = std::chrono::steady_clock::now();
  p->rs = make_render_scene(scene, p->world);
  if (opt.width) p->rs.camera.width = *opt.width;
  if (opt.height) p->rs.camera.height = *opt.height;
  rep.setup_seconds = since(t1);
  rep.width = fw;
  rep.height = fh;

  render::RenderSettings& set = p->set;
  set.integrator = integrator;
  set.spp = spp;
  set.time_limit = time_limit;
  set.max_depth = scene.render.max_depth;
  set.seed = opt.seed.value_or(scene.world.seed);
  if (opt.window) set.window = *opt.window;
  set.aov_depth = aov_depth;
  set.aov_transmittance = aov_trans;
  set.filter = scene.render.filter == "trilinear" ? render::VolumeFilter::Trilinear : render::VolumeFilter::Nearest;
  set.memory_budget = budget;
  set.memory_used = used;
  set.budget_label = budget_label;
  set.light_cache_cell = opt.light_cache_cell;
  set.progress = opt.progress;
  return p;
}

}  // namespace

std::vector<std::string> write_render_outputs(const Scene& scene, const fs::path& image, const render::Film& film,
                                              std::optional<double>* exposure_ev) {
  std::vector<std::unique_ptr<AtomicFile>> outs;
  std::vector<std::string> names;
  const auto stage = [&](const fs::path& p) {
    outs.push_back(std::make_unique<AtomicFile>(p));
    names.push_back(p.string());
    return outs.back()->temp_path();
  };
  const size_t n = size_t(film.width) * size_t(film.height);
  if (film.rgb.size() != 3 * n || (!film.depth.empty() && film.depth.size() != n) ||
      (!film.transmittance.empty() && film.transmittance.size() != n))
    throw InputError(fmt::format("{}: the film's buffers do not hold {} × {} pixels", image.string(), film.width, film.height));
  const fs::path stem = image.parent_path() / image.stem();
  // the EXRs' capture date is the scene's (its sun's date and time), not the wall clock's:
  // the same render is the same bytes, in one process or assembled from tiles
  io::ImageMetadata meta;
  meta.datetime = scene_datetime(scene);
  if (image.extension() == ".png") {
    // the display image: exposure (fixed or from this film) and the tone curve; EXR keeps radiance
    std::vector<float> px = film.rgb;
    // auto: within the range a scene may set by hand (a night stays dark, not grey)
    const float ev = scene.camera.auto_exposure ? std::clamp(render::auto_exposure_ev(px.data(), n), -30.0f, 30.0f)
                                                : float(scene.camera.exposure);
    if (exposure_ev) *exposure_ev = ev;
    render::tone_map(px.data(), n, render::exposure_scale(ev), scene.camera.tone == "aces" ? render::ToneCurve::Aces : render::ToneCurve::None);
    io::write_image(stage(image), film.width, film.height, 3, px);
  } else if (image.extension() == ".exr") {
    io::write_image(stage(image), film.width, film.height, 3, film.rgb, meta);
  } else {
    throw InputError(fmt::format("-o {}: the image must end in .png (sRGB) or .exr (linear)", image.string()));
  }
  if (!film.depth.empty()) io::write_image(stage(stem.string() + "_depth.exr"), film.width, film.height, 1, film.depth, meta);
  if (!film.transmittance.empty())
    io::write_image(stage(stem.string() + "_transmittance.exr"), film.width, film.height, 1, film.transmittance, meta);
  for (auto& o : outs) o->commit();
  return names;
}

RenderReport render(const Scene& scene, const RenderOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::unique_ptr<Prepared> p = prepare(scene, opt, t0);
  RenderReport& rep = p->rep;
  render::RenderSettings& set = p->set;
  const bool to_file = !opt.image.empty() || !opt.film_out;
  if (to_file) {
    set.checkpoint_seconds = opt.checkpoint_seconds;
    set.checkpoint = [&](const render::Film& film) {
      write_render_outputs(scene, opt.image, film, &rep.exposure_ev);
      if (opt.log) opt.log(fmt::format("{}: {} spp so far ({:.1f} s)", opt.image.string(), film.spp, since(t0)));
    };
  }
  render::Film film = render::render(p->rs, set, rep.stats);
  rep.spp = film.spp;
  if (to_file) rep.files = write_render_outputs(scene, opt.image, film, &rep.exposure_ev);
  if (opt.film_out) *opt.film_out = std::move(film);
  rep.seconds = since(t0);
  return rep;
}

struct RenderSession::Impl {
  std::unique_ptr<Prepared> p;
  std::unique_ptr<render::Integrator> integrator;
  render::RenderStats setup_stats;
};

RenderSession::RenderSession(const Scene& scene, const RenderOptions& opt) : m(std::make_unique<Impl>()) {
  const auto t0 = std::chrono::steady_clock::now();
  if (opt.time.value_or(scene.render.time) > 0)
    throw InputError(fmt::format("{}: render.time: a render in windows takes a fixed number of samples (render.spp or --spp), "
                                 "not a time limit, so that its windows assemble into one image", scene.file.string()));
  if (opt.window) throw InputError("window: a render session takes its windows one by one, not in its options");
  RenderOptions o = opt;
  o.image.clear();
  render::Film unused;
  o.film_out = &unused;  // no file: the windows are returned
  m->p = prepare(scene, o, t0);
  // the integrator's caches against the budget beside a film of the whole image (the most a window needs)
  render::RenderSettings inner = m->p->set;
  inner.memory_used += render::film_bytes(m->p->rs.camera.width, m->p->rs.camera.height, inner.aov_depth, inner.aov_transmittance);
  const auto tc = std::chrono::steady_clock::now();
  m->integrator = render::make_integrator(m->p->rs, inner, m->setup_stats);
  m->setup_stats.cache_seconds = since(tc);
}

RenderSession::~RenderSession() = default;

int RenderSession::width() const { return m->p->rs.camera.width; }
int RenderSession::height() const { return m->p->rs.camera.height; }
const RenderReport& RenderSession::setup_report() const { return m->p->rep; }
const render::RenderStats& RenderSession::setup_stats() const { return m->setup_stats; }

render::Film RenderSession::render(const render::PixelWindow& window, render::RenderStats& stats, const Progress& progress) const {
  check_window(window, width(), height());
  render::RenderSettings set = m->p->set;
  set.window = window;
  set.progress = progress;
  return render::render(m->p->rs, *m->integrator, set, stats);
}

}  // namespace wg::scene
