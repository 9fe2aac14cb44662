// The sky as an emitter at infinity (SPEC.md §6, §6b): radiance arriving from every direction
// a ray escapes along, evaluated, importance-sampled and with the pdf of its sampling, so
// both integrators light from it and volpath can combine it with BSDF and phase sampling
// by multiple importance. Two models:
// - `gradient`: between `horizon` and `zenith` (sqrt(cos θ) blend above the horizon, the
//   horizon colour below it); a constant sky is the case zenith = horizon.
// - `physical`: the Hosek–Wilkie clear sky for a sun direction, turbidity and ground albedo
//   (render/hosek_wilkie.h). Below the horizon it is the model's ground: a Lambertian plane of
//   the ground albedo lit by the sky and the sun (docs/decisions.md). With the sun below the
//   horizon the sky is the model's at elevation 0 dimmed by e^{elevation / 2°}. The sun's
//   disc (0.5358°, the model's solar radiance) is `sun_disc()`, seen by camera rays and
//   specular paths only: everything else is lit by the sun as a delta light of
//   `sun_irradiance()`, so the disc is never counted twice.
#pragma once

#include <optional>

#include <worldgen/core/math.h>
#include <worldgen/render/color.h>
#include <worldgen/render/hosek_wilkie.h>
#include <worldgen/render/sampling.h>

namespace wg::render {

struct PhysicalSky {
  float turbidity = 3.0f;        ///< [1, 10]
  Rgb ground_albedo{0.3f};       ///< [0, 1] per channel
  Vec3f sun_direction{0, 1, 0};  ///< unit, toward the sun (y up)
  float sky_scale = 1.0f, sun_scale = 1.0f;
};

class Sky {
 public:
  Sky() : Sky(Rgb(0.25f, 0.45f, 0.9f), Rgb(0.7f, 0.8f, 0.95f)) {}
  Sky(const Rgb& zenith, const Rgb& horizon);
  explicit Sky(const PhysicalSky& p);

  /// @brief Radiance arriving from unit direction d (pointing toward the sky), the sun's disc
  /// excluded.
  Rgb radiance(const Vec3f& d) const {
    return m_physical ? physical_radiance(d) : gradient_radiance(d);
  }
  /// @brief The sun's disc seen along d (0 off the disc or without a physical sun).
  Rgb sun_disc(const Vec3f& d) const {
    return m_sun_visible && dot(d, m_sun_dir) >= m_sun_cos ? m_sun_disc : Rgb(0.0f);
  }
  /// @brief A direction drawn roughly in proportion to the radiance's luminance; `pdf` per
  /// steradian. Returns the radiance there.
  Rgb sample(float u1, float u2, Vec3f& d, float& pdf) const;
  /// @brief The pdf with which sample() draws d.
  float pdf(const Vec3f& d) const;
  bool black() const { return m_black; }
  bool physical() const { return m_physical; }
  const Rgb& zenith() const { return m_zenith; }
  const Rgb& horizon() const { return m_horizon; }
  /// @brief Physical sky: the sun's irradiance on a surface facing it (0 below the horizon).
  const Rgb& sun_irradiance() const { return m_sun_irradiance; }
  const Vec3f& sun_direction() const { return m_sun_dir; }
  /// @brief The mean radiance over the sphere (the sun's disc excluded).
  const Rgb& mean_radiance() const { return m_mean; }

 private:
  void tabulate();
  Rgb gradient_radiance(const Vec3f& d) const {
    const float t = std::sqrt(std::clamp(d.y, 0.0f, 1.0f));
    return m_horizon * (1.0f - t) + m_zenith * t;
  }
  Rgb physical_radiance(const Vec3f& d) const;

  Rgb m_zenith, m_horizon;
  bool m_black = false;
  bool m_uniform = false;  // zenith == horizon: sampled uniformly over the sphere, exactly
  Distribution2D m_dist;  // over (φ/2π, (1 − y)/2): equal-area bins, dω = 4π du dv
  Rgb m_mean;
  // physical
  bool m_physical = false;
  std::optional<HosekWilkie> m_model;
  Vec3f m_sun_dir{0, 1, 0};
  float m_sky_scale = 1.0f;  // sky_scale × the twilight dimming
  Rgb m_ground;              // radiance of the model's ground
  bool m_sun_visible = false;
  float m_sun_cos = 1.0f;
  Rgb m_sun_disc, m_sun_irradiance;
};

}  // namespace wg::render
