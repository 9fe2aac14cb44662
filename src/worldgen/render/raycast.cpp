// SPEC.md §6: the paper's hybrid ray tracer. Camera rays meet geometry (Embree) and volumes
// (NanoVDB HDDA); along the ray, media are integrated exactly per piecewise-constant piece,
//   I_v = Σ_pieces T(x, t0) · S · (1 − e^{−σ_t Δ}) / σ_t,   T ← T·e^{−σ_t Δ},
// with S the single-scattered light toward every light (Henyey–Greenstein phase, cached
// transmittance toward the light) plus emission; at the first surface (a geometric object or
// an iso-surface inside a volume) I = I_v + τ·I_s with Whitted/Phong I_s, reflection and
// transmission rays up to max_depth (Mitsuba's counting); rays that escape see the sky.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>

#include <worldgen/core/error.h>
#include <worldgen/core/parallel.h>
#include <worldgen/core/rng.h>
#include <worldgen/render/light_cache.h>
#include <worldgen/render/render.h>

namespace wg::render {

namespace {

using Clock = std::chrono::steady_clock;
constexpr float kInf = 1e30f;

struct Counters {
  uint64_t camera = 0, shadow = 0, secondary = 0;
  double volume_s = 0, geometry_s = 0;
};

struct Aov {
  float depth = 0, transmittance = 1;
};

struct Tagged {
  volume::MediumSegment seg;
  uint32_t volume;
};

class Tracer {
 public:
  Tracer(const RenderScene& s, const RenderSettings& set, const LightCache& cache, const std::vector<float>& sigma_t)
      : m_s(s), m_set(set), m_cache(cache), m_sigma_t(sigma_t), m_ambient(s.sky.ambient()) {}

  Counters counters;

  bool allowed(int depth) const { return m_set.max_depth < 0 || depth <= m_set.max_depth; }

  Vec3f trace(const Vec3f& o, const Vec3f& d, int depth, float tmin, Aov* aov) {
    if (!allowed(depth)) return {};
    // geometry first: it bounds the volume march
    auto t0 = Clock::now();
    const geometry::SurfaceHit gh = m_s.geometry ? m_s.geometry->intersect(o, d, tmin, kInf) : geometry::SurfaceHit{};
    auto t1 = Clock::now();
    counters.geometry_s += std::chrono::duration<double>(t1 - t0).count();
    float t_end = gh.hit() ? gh.t : kInf;
    Vec3f normal = gh.normal;
    int32_t material = gh.material;
    float offset = 1e-4f * (1.0f + (gh.hit() ? gh.t : 0.0f));

    // volumes: media segments and the nearest iso-surface
    // (the buffers are free again before shade() recurses)
    std::vector<Tagged>& segs = m_segs;
    segs.clear();
    uint32_t volumes_with_media = 0;
    for (uint32_t vi = 0; vi < m_s.volumes.size(); ++vi) {
      const auto& v = *m_s.volumes[vi];
      m_local.clear();
      const volume::SurfaceCrossing c = v.march(o, d, tmin, t_end, v.has_media() ? &m_local : nullptr, v.has_surfaces());
      if (c.hit() && c.t < t_end) {
        t_end = c.t;
        normal = c.normal;
        material = c.material;
        offset = 0.75f * float(v.lattice().voxel);
      }
      if (!m_local.empty()) ++volumes_with_media;
      for (const auto& sgm : m_local) segs.push_back({sgm, vi});
    }
    counters.volume_s += std::chrono::duration<double>(Clock::now() - t1).count();

    // media along [tmin, t_end]
    Vec3f L{};
    float T = 1.0f;
    if (!segs.empty()) integrate_media(segs, volumes_with_media, o, d, t_end, depth, L, T);
    if (aov) {
      aov->depth = t_end < kInf ? t_end : 0.0f;
      aov->transmittance = T;
    }
    if (T <= kOpaque) return L;
    if (material < 0) return L + m_s.sky.radiance(d) * T;
    const Vec3f p = o + d * t_end;
    return L + shade(p, normal, d, material, depth, offset) * T;
  }

 private:
  static constexpr int kMaxRecursion = 64;  // max_depth = −1 still ends between two mirrors
  static constexpr float kOpaque = 1e-4f;

  // The source (in-scattered light toward every light and from the sky, plus emission) of the
  // segments active over a piece, at point x.
  Vec3f source_at(const std::vector<Tagged>& segs, size_t first, float a, float e, const Vec3f& x, const Vec3f& d,
                  bool light, float& sigma_t, float& voxel) const {
    sigma_t = 0.0f;
    voxel = kInf;
    Vec3f src{};
    for (size_t k = first; k < segs.size() && segs[k].seg.t0 <= a; ++k) {
      const Tagged& s = segs[k];
      if (s.seg.t1 < e) continue;
      const Material& m = m_s.materials[size_t(s.seg.material)];
      sigma_t += s.seg.density * m.sigma_t();
      voxel = std::min(voxel, float(m_s.volumes[s.volume]->lattice().voxel));
      src += m.emission * s.seg.density;
      if (!light || m.sigma_s <= 0.0f) continue;
      const float ss = s.seg.density * m.sigma_s;
      for (size_t li = 0; li < m_s.lights.size(); ++li) {
        Vec3f ldir, E;
        float dist;
        light_at(m_s.lights[li], x, ldir, E, dist);
        src += E * (ss * henyey_greenstein(dot(ldir, d), m.g) * m_cache.lookup(s.volume, li, x));
      }
      src += m_ambient * (ss * m_cache.lookup(s.volume, m_s.lights.size(), x));
    }
    return src;
  }

  // ∫0^Δ S(t)·e^{−σ t} dt for a source known at both ends: exact when S varies exponentially
  // (a homogeneous medium lit through more of itself), linear where an end is zero.
  static float piece_integral(float s0, float s1, float sigma, float dt) {
    if (s0 <= 0.0f && s1 <= 0.0f) return 0.0f;
    if (s0 > 0.0f && s1 > 0.0f) {
      const float k = sigma + std::log(s0 / s1) / dt;
      return std::fabs(k * dt) > 1e-5f ? s0 * (1.0f - std::exp(-k * dt)) / k : s0 * dt;
    }
    const float sd = sigma * dt;
    if (sd < 1e-4f) return 0.5f * (s0 + s1) * dt;
    const float E = std::exp(-sd), A = (1.0f - E) / sigma, B = (1.0f - E * (1.0f + sd)) / (sigma * sigma);
    return s0 * A + (s1 - s0) / dt * B;
  }

  // I_v over pieces where every overlapping volume's density is constant; pieces longer than
  // a voxel (uniform tiles) are cut to voxels so the light's variation is followed.
  void integrate_media(std::vector<Tagged>& segs, uint32_t nvol, const Vec3f& o, const Vec3f& d, float t_end, int depth,
                       Vec3f& L, float& T) {
    const bool light = m_set.max_depth < 0 || depth + 1 <= m_set.max_depth;  // single scattering is a path of 2
    if (nvol > 1) std::stable_sort(segs.begin(), segs.end(), [](const Tagged& a, const Tagged& b) { return a.seg.t0 < b.seg.t0; });
    m_breaks.clear();
    for (const auto& s : segs) {
      if (s.seg.t0 >= t_end) continue;
      m_breaks.push_back(s.seg.t0);
      m_breaks.push_back(std::min(s.seg.t1, t_end));
    }
    std::sort(m_breaks.begin(), m_breaks.end());
    m_breaks.erase(std::unique(m_breaks.begin(), m_breaks.end()), m_breaks.end());
    size_t first = 0;  // segments before `first` end before the current piece
    for (size_t b = 0; b + 1 < m_breaks.size(); ++b) {
      const float a = m_breaks[b], e = m_breaks[b + 1];
      if (e <= a) continue;
      while (first < segs.size() && segs[first].seg.t1 <= a) ++first;
      float sigma_t, voxel;
      Vec3f s0 = source_at(segs, first, a, e, o + d * a, d, light, sigma_t, voxel);
      if (sigma_t <= 0.0f && s0 == Vec3f()) continue;
      const int n = std::clamp(int(std::ceil((e - a) / voxel)), 1, 4096);
      const float dt = (e - a) / float(n);
      for (int i = 0; i < n; ++i) {
        float st1, v1;
        const Vec3f s1 = source_at(segs, first, a, e, o + d * (a + dt * float(i + 1)), d, light, st1, v1);
        L += Vec3f(piece_integral(s0.x, s1.x, sigma_t, dt), piece_integral(s0.y, s1.y, sigma_t, dt),
                   piece_integral(s0.z, s1.z, sigma_t, dt)) * T;
        T *= std::exp(-sigma_t * dt);
        if (T <= kOpaque) {
          T = 0.0f;
          return;
        }
        s0 = s1;
      }
    }
  }

  Vec3f shade(const Vec3f& p, Vec3f n, const Vec3f& d, int32_t mi, int depth, float offset) {
    const Material& m = m_s.materials[size_t(mi)];
    const bool entering = dot(n, d) < 0.0f;
    const Vec3f nf = entering ? n : -n;  // facing the incoming ray
    Vec3f I{};
    if (m_set.max_depth < 0 || depth + 1 <= m_set.max_depth) {
      const Vec3f po = p + nf * offset;
      const Vec3f albedo = m.color * m.kd;
      if (m_ambient.x + m_ambient.y + m_ambient.z > 0.0f && m.kd > 0.0f) {
        ++counters.shadow;
        I += albedo * m_ambient * transmittance(m_s, m_sigma_t, po, {0.0f, 1.0f, 0.0f}, kInf);
      }
      for (const Light& l : m_s.lights) {
        Vec3f ldir, E;
        float dist;
        light_at(l, po, ldir, E, dist);
        const float cos_l = dot(nf, ldir);
        if (cos_l <= 0.0f) continue;
        ++counters.shadow;
        const float tl = transmittance(m_s, m_sigma_t, po, ldir, dist);
        if (tl <= 0.0f) continue;
        Vec3f f = albedo * float(1.0 / kPi);
        if (m.ks > 0.0f) {
          const Vec3f h = normalize(ldir - d);
          f += Vec3f(m.ks * (m.shininess + 8.0f) / (8.0f * float(kPi)) * std::pow(std::max(dot(nf, h), 0.0f), m.shininess));
        }
        I += f * E * (cos_l * tl);
      }
    }
    if (depth + 1 > kMaxRecursion || !(m_set.max_depth < 0 || depth + 1 <= m_set.max_depth)) return I;
    // Whitted: mirror reflection and transmission
    float kr = m.kr;
    if (m.kt > 0.0f) {
      const float eta = entering ? 1.0f / m.ior : m.ior;
      const float c = -dot(nf, d);
      const float k = 1.0f - eta * eta * (1.0f - c * c);
      if (k < 0.0f) {
        kr += m.kt;  // total internal reflection
      } else {
        const Vec3f tdir = normalize(d * eta + nf * (eta * c - std::sqrt(k)));
        ++counters.secondary;
        I += trace(p - nf * offset, tdir, depth + 1, 0.0f, nullptr) * m.kt;
      }
    }
    if (kr > 0.0f) {
      const Vec3f r = d - nf * (2.0f * dot(d, nf));
      ++counters.secondary;
      I += trace(p + nf * offset, r, depth + 1, 0.0f, nullptr) * kr;
    }
    return I;
  }

  const RenderScene& m_s;
  const RenderSettings& m_set;
  const LightCache& m_cache;
  const std::vector<float>& m_sigma_t;
  Vec3f m_ambient;
  std::vector<Tagged> m_segs;
  std::vector<volume::MediumSegment> m_local;
  std::vector<float> m_breaks;
};

}  // namespace

Film render_raycast(const RenderScene& scene, const RenderSettings& set, RenderStats& stats) {
  const auto start = Clock::now();
  std::vector<float> sigma_t;
  for (const auto& m : scene.materials) sigma_t.push_back(m.sigma_t());
  set.progress("light cache", 0.0);
  const LightCache cache(scene, sigma_t, set.light_cache_cell, stats);
  stats.cache_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  set.progress("light cache", 1.0);

  const Camera& cam = scene.camera;
  Film film;
  film.width = cam.width;
  film.height = cam.height;
  film.rgb.assign(size_t(cam.width) * size_t(cam.height) * 3, 0.0f);
  if (set.aov_depth) film.depth.assign(size_t(cam.width) * size_t(cam.height), 0.0f);
  if (set.aov_transmittance) film.transmittance.assign(size_t(cam.width) * size_t(cam.height), 0.0f);

  constexpr int kTile = 16;
  const int tx = (cam.width + kTile - 1) / kTile, ty = (cam.height + kTile - 1) / kTile;
  std::atomic<size_t> done{0};
  std::atomic<uint64_t> cam_rays{0}, shadow{0}, secondary{0};
  std::atomic<int64_t> vol_us{0}, geo_us{0};
  const size_t tiles = size_t(tx) * size_t(ty);
  parallel_for(tiles, 1, [&](size_t b, size_t e) {
    Tracer tracer(scene, set, cache, sigma_t);
    for (size_t tile = b; tile < e; ++tile) {
      if (set.progress.should_stop()) return;
      const int x0 = int(tile % size_t(tx)) * kTile, y0 = int(tile / size_t(tx)) * kTile;
      for (int y = y0; y < std::min(y0 + kTile, cam.height); ++y)
        for (int x = x0; x < std::min(x0 + kTile, cam.width); ++x) {
          const size_t pix = size_t(y) * size_t(cam.width) + size_t(x);
          // per-pixel stream: the image does not depend on which thread renders the tile
          Pcg32 rng(derive_seed(set.seed, uint64_t(pix)));
          Vec3f sum{};
          float depth = 0, trans = 0;
          for (int s = 0; s < set.spp; ++s) {
            const float jx = set.spp == 1 ? 0.5f : rng.next_float(), jy = set.spp == 1 ? 0.5f : rng.next_float();
            const Vec3f dir = cam.direction(float(x) + jx, float(y) + jy);
            Aov aov;
            sum += tracer.trace(cam.position, dir, 1, 0.0f, &aov);
            depth += aov.depth;
            trans += aov.transmittance;
          }
          const float inv = 1.0f / float(set.spp);
          film.rgb[3 * pix] = sum.x * inv;
          film.rgb[3 * pix + 1] = sum.y * inv;
          film.rgb[3 * pix + 2] = sum.z * inv;
          if (!film.depth.empty()) film.depth[pix] = depth * inv;
          if (!film.transmittance.empty()) film.transmittance[pix] = trans * inv;
          tracer.counters.camera += uint64_t(set.spp);
        }
      const size_t n = ++done;
      set.progress("render", double(n) / double(tiles));
    }
    cam_rays += tracer.counters.camera;
    shadow += tracer.counters.shadow;
    secondary += tracer.counters.secondary;
    vol_us += int64_t(tracer.counters.volume_s * 1e6);
    geo_us += int64_t(tracer.counters.geometry_s * 1e6);
  });
  if (set.progress.should_stop()) throw Cancelled();
  stats.camera_rays = cam_rays;
  stats.shadow_rays = shadow;
  stats.secondary_rays = secondary;
  stats.volume_seconds = double(vol_us) * 1e-6;
  stats.geometry_seconds = double(geo_us) * 1e-6;
  stats.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return film;
}

}  // namespace wg::render
