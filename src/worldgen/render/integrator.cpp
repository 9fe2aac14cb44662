// The progressive driver shared by every integrator: passes of samples over 16 × 16 tiles,
// a worker per task, per-(pixel, sample) random streams; a pass is added to the image only
// once complete, so a cancelled render returns a consistent picture of the passes done.
#include <worldgen/render/integrator.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>

#include <worldgen/core/error.h>
#include <worldgen/core/parallel.h>
#include <worldgen/render/budget.h>
#include <worldgen/render/light_cache.h>
#include <worldgen/render/surfaces.h>

namespace wg::render {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr int kTile = 16;
constexpr int kMaxPassSpp = 16;

// The AOVs of one camera ray: distance to the first surface and the transmittance to it.
void camera_aov(const RenderScene& s, const std::vector<Vec3f>& sigma_t, VolumeFilter filter, const Vec3f& o, const Vec3f& d,
                float& depth, float& trans) {
  const SurfaceInteraction si = find_surface(s, o, d, 0.0f, 1e30f, false, filter);
  depth = si.hit() ? si.t : 0.0f;
  const volume::MarchOptions opt{.water_medium = true, .find_surface = false, .inside_water = false, .filter = filter};
  Vec3f tau{};
  const float tmax = si.hit() ? si.t : 1e30f;
  for (const auto& v : s.volumes) {
    bool blocked = false;
    tau += v->optical_depth(o, d, 0.0f, tmax, sigma_t.data(), opt, blocked);
  }
  tau += s.atmosphere.optical_depth(o, d, 0.0f, tmax);  // the air up to the surface or its ceiling
  trans = average(exp(-tau));
}

}  // namespace

uint64_t film_bytes(int width, int height, bool depth, bool transmittance) {
  const uint64_t px = uint64_t(width) * uint64_t(height);
  const uint64_t aovs = uint64_t(depth) + uint64_t(transmittance);
  // float image + AOVs, and double accumulators (total and current pass) for each
  return px * ((3 + aovs) * sizeof(float) + 2 * (3 + aovs) * sizeof(double));
}

std::unique_ptr<Integrator> make_integrator(const RenderScene& scene, const RenderSettings& settings, RenderStats& stats) {
  if (settings.integrator == "raycast") return make_raycast(scene, settings, stats);
  if (settings.integrator == "volpath") return make_volpath(scene, settings, stats);
  throw InputError(fmt::format("integrator: must be \"raycast\" or \"volpath\", got \"{}\"", settings.integrator));
}

Film render(const RenderScene& scene, const RenderSettings& set, RenderStats& stats) {
  const auto start = Clock::now();
  const Camera& cam = scene.camera;
  const PixelWindow win = set.window.empty() ? PixelWindow{0, 0, cam.width, cam.height} : set.window;
  // the film first (cheap to check), then the integrator's caches
  const uint64_t film = film_bytes(win.width(), win.height(), set.aov_depth, set.aov_transmittance);
  {
    MemoryBudget budget(set.memory_budget, set.memory_used, set.budget_label);
    budget.charge(film, fmt::format("a {} × {} film", win.width(), win.height()));
  }
  RenderSettings inner = set;
  inner.memory_used = set.memory_used + film;
  const auto cache_start = Clock::now();
  const std::unique_ptr<Integrator> integrator = make_integrator(scene, inner, stats);
  stats.cache_seconds = since(cache_start);
  Film f = render(scene, *integrator, set, stats);
  stats.seconds = since(start);
  return f;
}

Film render(const RenderScene& scene, const Integrator& integrator_ref, const RenderSettings& set, RenderStats& stats) {
  const auto start = Clock::now();
  const Camera& cam = scene.camera;
  const CameraFrame frame(cam);
  const bool aovs = set.aov_depth || set.aov_transmittance;
  const PixelWindow win = set.window.empty() ? PixelWindow{0, 0, cam.width, cam.height} : set.window;
  if (win.x0 < 0 || win.y0 < 0 || win.x1 > cam.width || win.y1 > cam.height)
    throw InputError(fmt::format("window: pixels [{}, {}) × [{}, {}) must lie within the {} × {} image", win.x0, win.x1, win.y0,
                                 win.y1, cam.width, cam.height));
  const Integrator* integrator = &integrator_ref;
  stats.memory_bytes += film_bytes(win.width(), win.height(), set.aov_depth, set.aov_transmittance);

  std::vector<Vec3f> sigma_t;
  for (const auto& m : scene.materials) sigma_t.push_back(m.sigma_t());
  const int ww = win.width(), wh = win.height();
  const size_t npx = size_t(ww) * size_t(wh);
  std::vector<double> total(npx * 3, 0.0), pass(npx * 3, 0.0), total_aov(npx * 2, 0.0), pass_aov(aovs ? npx * 2 : 0, 0.0);
  const int tx = (ww + kTile - 1) / kTile, ty = (wh + kTile - 1) / kTile;
  const size_t tiles = size_t(tx) * size_t(ty);
  const bool centre = set.spp == 1 && set.time_limit <= 0;  // one sample: the pixel centre
  const int target = std::max(set.spp, 1);

  std::mutex stats_mutex;
  int done = 0, pass_spp = 1;
  double per_spp = 0.0;  // seconds per sample per pixel, from the last pass
  auto last_checkpoint = Clock::now();
  const auto sampling_start = Clock::now();
  const auto make_film = [&](int spp) {
    Film f;
    f.width = ww;
    f.height = wh;
    f.x0 = win.x0;
    f.y0 = win.y0;
    f.spp = spp;
    f.rgb.resize(npx * 3);
    const double inv = 1.0 / double(std::max(spp, 1));
    for (size_t i = 0; i < npx * 3; ++i) f.rgb[i] = float(total[i] * inv);
    if (set.aov_depth) {
      f.depth.resize(npx);
      for (size_t i = 0; i < npx; ++i) f.depth[i] = float(total_aov[2 * i] * inv);
    }
    if (set.aov_transmittance) {
      f.transmittance.resize(npx);
      for (size_t i = 0; i < npx; ++i) f.transmittance[i] = float(total_aov[2 * i + 1] * inv);
    }
    return f;
  };

  while (done < target) {
    int n = std::min(pass_spp, target - done);
    if (set.time_limit > 0) {
      // at least one pass, however short the limit
      const double left = set.time_limit - since(sampling_start);
      if (left <= 0.0 && done > 0) break;
      if (per_spp > 0.0) n = std::clamp(int(left / per_spp), 1, n);
    }
    const auto pass_start = Clock::now();
    std::atomic<bool> stopped{false};
    std::atomic<size_t> tiles_done{0};
    parallel_for(tiles, 1, [&](size_t b, size_t e) {
      const std::unique_ptr<Integrator::Worker> worker = integrator->make_worker();
      for (size_t tile = b; tile < e; ++tile) {
        if (stopped.load(std::memory_order_relaxed) || set.progress.should_stop()) {
          stopped = true;
          break;
        }
        const int x0 = win.x0 + int(tile % size_t(tx)) * kTile, y0 = win.y0 + int(tile / size_t(tx)) * kTile;
        for (int y = y0; y < std::min(y0 + kTile, win.y1); ++y)
          for (int x = x0; x < std::min(x0 + kTile, win.x1); ++x) {
            // the random streams follow the pixel's place in the whole image, the buffers the window
            const uint64_t image_pix = uint64_t(y) * uint64_t(cam.width) + uint64_t(x);
            const size_t pix = size_t(y - win.y0) * size_t(ww) + size_t(x - win.x0);
            double sum[3] = {0, 0, 0}, aov[2] = {0, 0};
            for (int s = done; s < done + n; ++s) {
              Sampler sampler(set.seed, image_pix, uint64_t(s));
              const float jx = centre ? 0.5f : sampler.get1d(), jy = centre ? 0.5f : sampler.get1d();
              const Ray ray{cam.position, frame.direction(float(x) + jx, float(y) + jy)};
              const Rgb L = worker->sample(ray, sampler);
              // a non-finite sample is a bug; never let it poison the pixel
              if (is_finite(L))
                for (int c = 0; c < 3; ++c) sum[c] += double(L[c]);
              if (aovs) {
                float depth, trans;
                camera_aov(scene, sigma_t, set.filter, ray.o, ray.d, depth, trans);
                aov[0] += double(depth);
                aov[1] += double(trans);
              }
            }
            for (int c = 0; c < 3; ++c) pass[3 * pix + size_t(c)] = sum[c];
            if (aovs) {
              pass_aov[2 * pix] = aov[0];
              pass_aov[2 * pix + 1] = aov[1];
            }
          }
        const size_t k = ++tiles_done;
        const double frac = set.time_limit > 0 ? std::min(since(sampling_start) / set.time_limit, 1.0)
                                               : (double(done) + double(n) * double(k) / double(tiles)) / double(target);
        set.progress("render", std::min(frac, 1.0));
      }
      std::lock_guard lock(stats_mutex);
      worker->add_stats(stats);
    });
    if (stopped) break;
    for (size_t i = 0; i < npx * 3; ++i) total[i] += pass[i];
    if (aovs)
      for (size_t i = 0; i < npx * 2; ++i) total_aov[i] += pass_aov[i];
    done += n;
    ++stats.passes;
    per_spp = since(pass_start) / double(n);
    pass_spp = std::min(pass_spp * 2, kMaxPassSpp);
    if (set.checkpoint && set.checkpoint_seconds > 0 && done < target &&
        std::chrono::duration<double>(Clock::now() - last_checkpoint).count() >= set.checkpoint_seconds) {
      set.checkpoint(make_film(done));
      last_checkpoint = Clock::now();
    }
  }
  if (done == 0) throw Cancelled();  // stopped before the first pass completed
  stats.interrupted = done < target && set.progress.should_stop();
  stats.spp = done;
  stats.seconds = since(start);
  return make_film(done);
}

}  // namespace wg::render
