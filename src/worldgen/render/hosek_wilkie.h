// The Hosek–Wilkie 2012 clear-sky model in RGB and the Hosek–Wilkie 2013 solar radiance
// (SPEC.md §6b). The published coefficient tables (hosek_wilkie_data.cpp, 3-clause BSD) are
// evaluated here: quintic Bézier interpolation in (elevation / 90°)^(1/3) between the six
// control points, linear in turbidity and ground albedo, and the model's radiance
//   F(θ, γ) = (1 + A e^{B / (cos θ + 0.01)}) (C + D e^{E γ} + F cos²γ + G χ(I, γ) + H √cos θ),
//   χ(g, γ) = (1 + cos²γ) / (1 + g² − 2 g cos γ)^{3/2},   L = F · L_M,
// θ the view direction's zenith angle and γ its angle to the sun. Radiance is in Mitsuba 3's
// RGB units (the reference's tristimulus divided by the CIE Y integral, 106.857), so a
// scene lit by this sky matches Mitsuba's `sunsky` emitter.
#pragma once

#include <cmath>

#include <worldgen/render/color.h>

namespace wg::render {

class HosekWilkie {
 public:
  /// @brief The solar disc's angular diameter (degrees), as in the model and Mitsuba.
  static constexpr double kSunDiameterDeg = 0.5358;

  /// @brief The sky for one sun elevation (radians; clamped to [0, π/2]), turbidity in
  /// [1, 10] and ground albedo per channel in [0, 1].
  HosekWilkie(float turbidity, const Rgb& ground_albedo, float sun_elevation);

  /// @brief Sky radiance toward a view direction with zenith cosine `cos_theta` (≥ 0) and
  /// angle `gamma` (radians) to the sun.
  Rgb radiance(float cos_theta, float gamma) const { return radiance(cos_theta, gamma, std::cos(gamma)); }
  /// @brief The same with cos γ known (no second trigonometric call).
  Rgb radiance(float cos_theta, float gamma, float cos_gamma) const;

  /// @brief The sun's irradiance on a surface facing it (the disc's radiance with its limb
  /// darkening integrated over the disc), for a sun at `sun_elevation` radians (≥ 0).
  static Rgb sun_irradiance(float turbidity, float sun_elevation);
  /// @brief The disc's solid angle, sr.
  static double sun_solid_angle();

 private:
  float m_params[3][9];
  float m_radiance[3];
};

}  // namespace wg::render
