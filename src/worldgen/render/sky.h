// The sky as an emitter at infinity (SPEC.md §6): radiance arriving from every direction a
// ray escapes along, evaluated, importance-sampled and with the pdf of its sampling, so
// both integrators light from it and volpath can combine it with BSDF and phase sampling
// by multiple importance. Today's model is the gradient between `horizon` and `zenith`
// (sqrt(cos θ) blend above the horizon, the horizon colour below it); a constant sky is
// the case zenith = horizon.
#pragma once

#include <worldgen/core/math.h>
#include <worldgen/render/color.h>
#include <worldgen/render/sampling.h>

namespace wg::render {

class Sky {
 public:
  Sky() : Sky(Rgb(0.25f, 0.45f, 0.9f), Rgb(0.7f, 0.8f, 0.95f)) {}
  Sky(const Rgb& zenith, const Rgb& horizon);

  /// @brief Radiance arriving from unit direction d (pointing toward the sky).
  Rgb radiance(const Vec3f& d) const;
  /// @brief A direction drawn roughly in proportion to the radiance's luminance; `pdf` per
  /// steradian. Returns the radiance there.
  Rgb sample(float u1, float u2, Vec3f& d, float& pdf) const;
  /// @brief The pdf with which sample() draws d.
  float pdf(const Vec3f& d) const;
  bool black() const { return m_black; }
  const Rgb& zenith() const { return m_zenith; }
  const Rgb& horizon() const { return m_horizon; }

 private:
  Rgb m_zenith, m_horizon;
  bool m_black = false;
  bool m_uniform = false;  // zenith == horizon: sampled uniformly over the sphere, exactly
  Distribution2D m_dist;  // over (φ/2π, (1 − y)/2): equal-area bins, dω = 4π du dv
};

}  // namespace wg::render
