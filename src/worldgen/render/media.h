// Participating media for unbiased tracking (SPEC.md §6a; pbrt-v4 `SampleT_maj`): the cloud
// voxels of every volume (density × material coefficients, nearest or trilinear) and, while
// a path is inside water, the water material's homogeneous medium. Majorants live apart from
// the density storage — a coarse grid per volume (volume/majorant.h) walked by a DDA — and
// overlapping volumes add along the ray. One tracking routine with a callback serves free
// flight (delta tracking) and transmittance (ratio tracking) alike.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <worldgen/render/atmosphere.h>
#include <worldgen/render/budget.h>
#include <worldgen/render/color.h>
#include <worldgen/render/film.h>
#include <worldgen/render/render_scene.h>
#include <worldgen/render/sampler.h>
#include <worldgen/render/sampling.h>
#include <worldgen/volume/majorant.h>
#include <worldgen/volume/render_volume.h>

namespace wg::render {

/// @brief A material's medium per unit density.
struct MediumCoefficients {
  Rgb sigma_a, sigma_s;
  Rgb emission;           ///< σ_a·L_e
  float g = 0;
  float sigma_max = 0;    ///< max channel of σ_t: the majorant per unit density
};

/// @brief What the media hold at one point: summed coefficients and the phase mixture, each
/// part with its own σ_s per channel (the air's Rayleigh share differs from red to blue).
struct MediumPoint {
  static constexpr int kMaxParts = 6;
  static constexpr float kRayleigh = 2.0f;  ///< a part's `g` that stands for Rayleigh's phase
  Rgb sigma_a, sigma_s, emission;
  int parts = 0;
  float g[kMaxParts] = {};
  Rgb part_s[kMaxParts];  ///< σ_s of each part
  Rgb sigma_t() const { return sigma_a + sigma_s; }
  /// @brief The phase value per channel at cos θ: Σ σ_s,i p_i / σ_s.
  Rgb phase(float cos_theta) const;
  /// @brief The density with which sample() draws a direction at cos θ (the mixture weighted
  /// by each part's mean σ_s).
  float pdf(float cos_theta) const;
  /// @brief A direction scattered from propagation direction d; `pdf` as pdf().
  Vec3f sample(const Vec3f& d, float u0, float u1, float u2, float& pdf) const;
};

/// @brief The scene's media, shared by every thread: coefficients and majorant grids.
class Media {
 public:
  /// @brief Builds each cloud volume's majorant grid (8-voxel cells, at most 4 M cells) and,
  /// if `dense`, the dense copies, charging `budget` first.
  Media(const RenderScene& scene, volume::Filter filter, MemoryBudget& budget, bool dense = true);
  const RenderScene& scene() const { return m_scene; }
  volume::Filter filter() const { return m_filter; }
  const MediumCoefficients& coefficients(int32_t material) const { return m_coeffs[size_t(material)]; }
  /// @brief Volumes with cloud media (indices into scene().volumes) and their majorants.
  const std::vector<uint32_t>& cloud_volumes() const { return m_cloud_volumes; }
  const volume::MajorantGrid& majorants(size_t i) const { return m_majorants[i]; }
  bool chromatic() const { return m_chromatic; }
  bool empty() const { return m_cloud_volumes.empty() && !m_scene.atmosphere.enabled; }
  const Atmosphere& atmosphere() const { return m_scene.atmosphere; }
  /// @brief A dense copy of cloud volume i's density (single-material volumes of at most
  /// 64 MiB; empty otherwise): one load per lookup instead of a tree walk.
  struct Dense {
    std::vector<float> density;
    Vec3d origin;
    float inv_voxel = 1;
    Vec3i dims;
    int32_t material = -1;
  };
  const Dense& dense(size_t i) const { return m_dense[i]; }

 private:
  const RenderScene& m_scene;
  volume::Filter m_filter;
  std::vector<MediumCoefficients> m_coeffs;
  std::vector<uint32_t> m_cloud_volumes;
  std::vector<volume::MajorantGrid> m_majorants;
  std::vector<Dense> m_dense;
  bool m_chromatic = false;
};

struct TrackingCounters {
  uint64_t steps = 0, segments = 0;
};

/// @brief Per-thread access to the media: density readers and the tracking routine.
class MediaTracker {
 public:
  explicit MediaTracker(const Media& media);

  /// @brief Samples tentative collisions along o + t·d, t ∈ [0, tmax), against the summed
  /// majorant σ̄ of every medium there (`water` ≥ 0: also that material's homogeneous medium):
  /// free-flight distances −ln(1 − u)/σ̄ within each piecewise-constant majorant segment.
  /// Calls `collide(t, p, σ̄)` at each; it returns false to stop. Returns true when the ray
  /// reached tmax (no stop). Because the majorant is one value for all channels, T_maj
  /// cancels out of every estimator and is not passed.
  /// `air` false leaves the air out (a caller that takes its transmittance in closed form).
  template <typename Collide>
  bool track(const Vec3f& o, const Vec3f& d, float tmax, int32_t water, Sampler& sampler, Collide&& collide, bool air = true);

  /// @brief The media at world point p (on a ray being tracked); `air` as for track().
  MediumPoint at(const Vec3f& p, int32_t water, bool air = true) const;

  TrackingCounters counters;

 private:
  // one majorant source per volume crossed, and water; merged into one segment stream
  struct Source {
    volume::MajorantDda dda;
    float t0 = 0, t1 = 0, sigma = 0;
    bool live = false;
    bool advance() {
      live = dda.next(t0, t1, sigma);
      return live;
    }
  };
  void start(const Vec3f& o, const Vec3f& d, float tmax) {
    m_t = 0.0f;
    for (size_t i = 0; i < m_sources.size(); ++i) {
      m_sources[i].dda = volume::MajorantDda(m_media.majorants(i), o, d, 0.0f, tmax);
      m_sources[i].advance();
    }
  }
  /// @brief The next segment of non-zero summed majorant.
  bool next_segment(float& t0, float& t1, float& sigma) {
    if (m_sources.size() != 1) return next_merged(t0, t1, sigma);
    // one volume (the common case): its non-empty cells in order
    Source& s = m_sources[0];
    while (s.live && (s.t1 <= m_t || s.sigma <= 0.0f)) s.advance();
    if (!s.live) return false;
    t0 = std::max(s.t0, m_t);
    t1 = s.t1;
    sigma = s.sigma;
    m_t = t1;
    ++counters.segments;
    return true;
  }
  bool next_merged(float& t0, float& t1, float& sigma);
  float dense_lookup(const Media::Dense& dn, const Vec3f& p, int32_t& material) const;

  const Media& m_media;
  std::vector<volume::RenderVolume::Reader> m_readers;  // per cloud volume
  std::vector<Source> m_sources;                       // per cloud volume
  float m_t = 0;
};

template <typename Collide>
bool MediaTracker::track(const Vec3f& o, const Vec3f& d, float tmax, int32_t water, Sampler& sampler, Collide&& collide, bool with_air) {
  const float sigma_w = water >= 0 ? m_media.coefficients(water).sigma_max : 0.0f;
  start(o, d, tmax);
  float t0, t1, sigma;
  bool grids = next_segment(t0, t1, sigma);
  // the air below its ceiling: [air0, air1), in majorant pieces ending at air_end
  const Atmosphere& air = m_media.atmosphere();
  float air0 = 0.0f, air1 = tmax, air_end = -1.0f, air_sigma = 0.0f;
  const bool has_air = with_air && air.clip(o.y, d.y, air0, air1);
  if (!grids && sigma_w <= 0.0f && !has_air) return true;  // nothing along the ray
  float t = 0.0f;
  // the optical depth to the next tentative collision, −ln(1 − u), spent across segments
  // (memorylessness: one logarithm per collision, not one per majorant cell)
  float remaining = sample_exponential(sampler.get1d(), 1.0f);
  while (true) {
    // the piece from t on over which the summed majorant is constant
    float seg_end = tmax, seg_sigma = sigma_w;  // water is homogeneous over the whole ray
    if (grids) {
      if (t0 <= t) {
        seg_end = std::min(seg_end, t1);
        seg_sigma += sigma;
      } else {
        seg_end = std::min(seg_end, t0);  // a gap in the grids
      }
    }
    if (has_air) {
      if (t < air0) {
        seg_end = std::min(seg_end, air0);
      } else if (t < air1) {
        if (t >= air_end) air_end = air.next_piece(o.y, d.y, t, air1, air_sigma);
        seg_end = std::min(seg_end, air_end);
        seg_sigma += air_sigma;
      }
    }
    if (seg_sigma > 0.0f) {
      while (true) {
        const float depth = seg_sigma * (seg_end - t);
        if (remaining >= depth) {
          remaining -= depth;
          break;
        }
        t += remaining / seg_sigma;
        ++counters.steps;
        if (!collide(t, o + d * t, seg_sigma)) return false;
        remaining = sample_exponential(sampler.get1d(), 1.0f);
      }
    }
    t = seg_end;
    if (t >= tmax) return true;
    if (grids && t >= t1) grids = next_segment(t0, t1, sigma);
    if (!grids && sigma_w <= 0.0f && !(has_air && t < air1)) return true;
  }
}

}  // namespace wg::render
