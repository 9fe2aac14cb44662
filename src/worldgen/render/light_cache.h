// Light transmittance caches for `raycast`'s single scattering (internal to render/): per
// medium volume, the transmittance — through every volume and the geometry — toward each
// light and toward each direction of a sky quadrature, at the corners of coarse cells (every
// r-th voxel corner) around the media, read back by trilinear interpolation of the optical
// depth (a deep shadow map in volume form). It replaces a shadow
// ray per voxel step by one per cell and direction.
//
// Sky quadrature: K directions c_k (a Fibonacci sphere) each standing for a cap of solid
// angle 4π/K (angular radius α). The sky light scattered toward −d at x is split in two:
//   ∫ p(ω·d) L(ω) T(x, ω) dω ≈ F·L(d)·T(x, d) + Σ_k W_k(d) L̄_k T_k(x).
// The forward cone within α of d carries F = P_HG(θ < α) (half the energy at g = 0.85) and
// takes the transmittance along d itself, which the ray being integrated knows exactly (what
// lies beyond x on it); fixed directions would miss the minimum of T there and overestimate.
// The rest uses the cached directions, W_k(d) = ∫_{cap k, θ > α} p(ω·d) dω normalised to
// 1 − F, read from a table of that integral (exact for any g, computed by inverting HG's
// CDF); L̄_k is the cap's mean sky radiance. A uniform sky in empty space is exact.
#pragma once

#include <vector>

#include <worldgen/core/progress.h>
#include <worldgen/render/budget.h>
#include <worldgen/render/film.h>
#include <worldgen/render/render_scene.h>
#include <worldgen/volume/render_volume.h>

namespace wg::render {

/// @brief Transmittance from p along unit dir over (0, tmax) per channel: 0 if geometry or a
/// solid blocks (iso-surfaces found as camera rays find them), else exp(−Σ optical depths).
Rgb transmittance(const RenderScene& scene, const std::vector<Vec3f>& sigma_t, const volume::MarchOptions& options, const Vec3f& p,
                  const Vec3f& dir, float tmax);

/// @brief Interpolates transmittances known at 8 cell corners with weights w: geometrically
/// (exp of the blended optical depths, exact for the exponential fall-off inside a medium,
/// where blending T itself overestimates between cells) unless a corner is (nearly) black —
/// a hard shadow of geometry or rock, blended linearly so it does not spread.
inline Rgb blend_transmittance(const Rgb* v, const float* w) {
  float lo = 1.0f;
  for (int a = 0; a < 8; ++a)
    if (w[a] > 0.0f) lo = std::min(lo, min_channel(v[a]));
  Rgb r{};
  if (lo < 1e-4f) {
    for (int a = 0; a < 8; ++a)
      if (w[a] > 0.0f) r += v[a] * w[a];
    return r;
  }
  for (int a = 0; a < 8; ++a)
    if (w[a] > 0.0f) r += Rgb(std::log(v[a].x), std::log(v[a].y), std::log(v[a].z)) * w[a];
  return exp(r);
}

class SkyQuadrature {
 public:
  SkyQuadrature() = default;
  /// @brief K directions over the sphere with the cap-mean radiance of `sky`, and a cap
  /// integral table for each asymmetry in `g_values`.
  SkyQuadrature(const Sky& sky, int directions, const std::vector<float>& g_values);
  size_t size() const { return m_dirs.size(); }
  const Vec3f& direction(size_t k) const { return m_dirs[k]; }
  /// @brief c_k = W_k(d)·L̄_k for the HG of table `g_index`, seen along view direction d.
  void weights(size_t g_index, const Vec3f& d, Rgb* c) const;
  /// @brief F, the HG energy within the forward cone of table g_index.
  float forward(size_t g_index) const { return m_forward[g_index]; }
  /// @brief The cap integral ∫_cap p(ω·d) dω of table g_index at cos(angle(cap centre, d)).
  float cap_integral(size_t g_index, float cos_theta) const;

 private:
  std::vector<Vec3f> m_dirs;
  std::vector<Rgb> m_radiance;
  std::vector<std::vector<float>> m_tables;  // per g, over cos θ ∈ [−1, 1]
  std::vector<float> m_forward;              // per g
};

class LightCache {
 public:
  struct Options {
    int sun_cell = 0;         ///< sun cells' edge in voxels (0 = about 400 000 cells per volume)
    int sky_directions = 64;  ///< 0 = no sky cache
    volume::Filter filter = volume::Filter::Nearest;
  };
  /// @brief Builds the caches of every medium volume (parallel, deterministic), charging
  /// `budget` first.
  LightCache(const RenderScene& scene, const std::vector<Vec3f>& sigma_t, const std::vector<float>& g_values, const Options& options,
             MemoryBudget& budget, RenderStats& stats, const Progress& progress);
  /// @brief Transmittance toward light l at world point p in volume v.
  Rgb sun(size_t volume, size_t light, const Vec3f& p) const;
  /// @brief The cells and trilinear weights of a sky lookup at p (slot −1: a cell outside
  /// the media, fully transparent); false where volume v has no sky cache.
  struct SkyCorners {
    int32_t slot[8];
    float w[8];
  };
  bool sky_corners(size_t volume, const Vec3f& p, SkyCorners& c) const;
  /// @brief Σ_k c_k·T_k of one stored cell (slot −1: Σ_k c_k). Callers cache it along a ray.
  Rgb sky_cell(size_t volume, int32_t slot, const Rgb* c) const;
  bool has_sky() const { return m_quadrature.size() > 0; }
  const SkyQuadrature& quadrature() const { return m_quadrature; }
  size_t cells() const;

 private:
  struct Grid {
    Vec3f origin;  // world position of sample (0, 0, 0): the lattice's min corner
    float inv_cell = 1, cell = 1;
    Vec3i dims;
    int layers = 0, channels = 1;  // per stored cell: layers × channels floats
    std::vector<int32_t> slot;     // per cell: its place in t, −1 where no medium needs it
    std::vector<float> t;
    size_t index(int i, int j, int k) const { return (size_t(i) * size_t(dims.y) + size_t(j)) * size_t(dims.z) + size_t(k); }
  };
  struct Corners {
    size_t idx[8];
    float w[8];
  };
  bool corners(const Grid& g, const Vec3f& p, Corners& c) const;
  static Grid layout(const volume::RenderVolume& vol, int r);
  static std::vector<uint8_t> needed_samples(const volume::RenderVolume& vol, const Grid& g);
  static size_t count_needed(const volume::RenderVolume& vol, int r);
  Grid build(const RenderScene& scene, const volume::RenderVolume& vol, const std::vector<Vec3f>& sigma_t, int r,
             const std::vector<Vec3f>& dirs, const std::vector<size_t>& lights, int channels, MemoryBudget& budget, RenderStats& stats,
             const volume::MarchOptions& mopt);

  std::vector<Grid> m_sun, m_sky;  // per volume (empty where the volume has no media)
  SkyQuadrature m_quadrature;
  size_t m_lights = 0;
};

}  // namespace wg::render
