// Air as an analytic participating medium over the whole scene (SPEC.md §6b): Rayleigh
// scattering β_R ∝ λ⁻⁴ (5.802, 13.558, 33.1 ×10⁻⁶ m⁻¹ at 680 / 550 / 440 nm, the RGB
// channels) with phase (3/16π)(1 + cos²θ), Mie scattering 3.996×10⁻⁶ and extinction
// 4.44×10⁻⁶ m⁻¹ with Henyey–Greenstein g = 0.8, each falling off as ρ(h) = e^{−h/H}
// (H = 8000 m, 1200 m) with the altitude h = y − sea_level. The air fills the slab between a
// floor (the scene's lowest point or sea level) and a ceiling `top` (5 km above the scene's
// highest point unless set): the sky model is the light arriving at that slab from outside,
// its ground below the floor (docs/decisions.md). No voxels: the optical depth along a ray has a closed form,
//   τ(t0, t1) = β H (ρ(h(t0)) − ρ(h(t1))) / d_y   (β ρ(h) L where d_y = 0),
// free flight is sampled against a piecewise-constant majorant (the density at each
// piece's lowest point), and transmittance is exact.
#pragma once

#include <algorithm>
#include <cmath>

#include <worldgen/render/color.h>

namespace wg::render {

struct Atmosphere {
  bool enabled = false;
  Rgb rayleigh{5.802e-6f, 13.558e-6f, 33.1e-6f};  ///< scattering at sea level, 1/m (× density)
  float mie_scattering = 3.996e-6f;                ///< 1/m at sea level (× haze)
  float mie_extinction = 4.44e-6f;
  float mie_g = 0.8f;
  float rayleigh_height = 8000.0f, mie_height = 1200.0f;  ///< scale heights, m
  float sea_level = 0.0f;                                 ///< y of altitude 0
  float top = 1e30f;                                      ///< y of the ceiling
  float bottom = -1e30f;  ///< y of the floor: a ray that falls past it without meeting the scene sees the sky model's ground

  /// @brief The lowest altitude the density follows (below it the density stays constant):
  /// keeps e^{−h/H} finite for rays that dive far below sea level.
  static constexpr float kFloor = -20000.0f;

  float rayleigh_density(float y) const { return std::exp(-std::max(y - sea_level, kFloor) / rayleigh_height); }
  float mie_density(float y) const { return std::exp(-std::max(y - sea_level, kFloor) / mie_height); }
  Rgb sigma_s(float y) const { return rayleigh * rayleigh_density(y) + Rgb(mie_scattering * mie_density(y)); }
  Rgb sigma_t(float y) const { return rayleigh * rayleigh_density(y) + Rgb(mie_extinction * mie_density(y)); }
  /// @brief The largest channel of σ_t at height y (blue: Rayleigh's largest).
  float sigma_max(float y) const {
    return std::max({rayleigh.x, rayleigh.y, rayleigh.z}) * rayleigh_density(y) + mie_extinction * mie_density(y);
  }

  /// @brief The part [t0, t1] of o + t·d that lies between the floor and the ceiling (false
  /// if none).
  bool clip(float oy, float dy, float& t0, float& t1) const {
    if (!enabled) return false;
    if (dy > 0.0f) {
      t1 = std::min(t1, (top - oy) / dy);
      t0 = std::max(t0, (bottom - oy) / dy);
    } else if (dy < 0.0f) {
      t0 = std::max(t0, (top - oy) / dy);
      t1 = std::min(t1, (bottom - oy) / dy);
    } else if (oy > top || oy < bottom) {
      return false;
    }
    return t1 > t0;
  }

  /// @brief ∫ e^{−h/H} dt over [t0, t1] along a ray with y(t) = oy + dy·t (exact, stable
  /// for |dy| → 0, the floor ignored: it only matters 20 km down).
  static double column(double oy, double dy, double t0, double t1, double sea, double H) {
    const double L = t1 - t0, h0 = oy + dy * t0 - sea;
    const double x = dy * L / H;
    const double rho0 = std::exp(-std::max(h0, double(kFloor)) / H);
    if (std::fabs(x) < 1e-6) return rho0 * L * (1.0 - 0.5 * x);
    return rho0 * L * (-std::expm1(-x)) / x;
  }

  /// @brief Optical depth per channel of [t0, t1] (clipped to the ceiling).
  Rgb optical_depth(const Vec3f& o, const Vec3f& d, float t0, float t1) const {
    if (!clip(o.y, d.y, t0, t1)) return {};
    const double cr = column(o.y, d.y, t0, t1, sea_level, rayleigh_height);
    const double cm = column(o.y, d.y, t0, t1, sea_level, mie_height);
    return rayleigh * float(cr) + Rgb(float(double(mie_extinction) * cm));
  }
  Rgb transmittance(const Vec3f& o, const Vec3f& d, float t0, float t1) const {
    return enabled ? exp(-optical_depth(o, d, t0, t1)) : Rgb(1.0f);
  }

  /// @brief The majorant pieces along a ray: [t, t_next) with σ̄ the largest σ_t in it (at
  /// its lowest point); a piece spans at most 0.4 Mie scale heights in altitude, so σ̄ is
  /// within e^{0.4} ≈ 1.5 of σ_t everywhere on it. A rising ray's air ends (σ̄ = 0 to t_end)
  /// where the optical depth left above it is below 1e-7.
  float next_piece(float oy, float dy, float t, float t_end, float& sigma) const {
    if (dy > 0.0f) {
      // rising: once all the air still ahead holds an optical depth below 1e-7, it ends here
      const float y = oy + dy * t;
      const float rest = (std::max({rayleigh.x, rayleigh.y, rayleigh.z}) * rayleigh_height * rayleigh_density(y) +
                          mie_extinction * mie_height * mie_density(y)) / dy;
      if (rest < 1e-7f) {
        sigma = 0.0f;
        return t_end;
      }
    }
    const float step = std::fabs(dy) > 1e-12f ? 0.4f * mie_height / std::fabs(dy) : t_end - t;
    const float t_next = std::min(t_end, t + step);
    const float y_low = dy >= 0.0f ? oy + dy * t : oy + dy * t_next;
    sigma = sigma_max(y_low);
    return t_next;
  }
};

/// @brief Rayleigh's phase function (3/16π)(1 + cos²θ).
inline float rayleigh_phase(float cos_theta) { return (3.0f / (16.0f * 3.14159265358979f)) * (1.0f + cos_theta * cos_theta); }

/// @brief cos θ drawn from Rayleigh's phase by inverting its CDF (3μ + μ³ + 4)/8 = u, the
/// real root of a depressed cubic.
inline float sample_rayleigh_cos(float u) {
  const float q = 4.0f - 8.0f * u;  // μ³ + 3μ + q = 0
  const float r = std::sqrt(0.25f * q * q + 1.0f);
  return std::clamp(std::cbrt(-0.5f * q + r) + std::cbrt(-0.5f * q - r), -1.0f, 1.0f);
}

}  // namespace wg::render
