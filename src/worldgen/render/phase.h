// Henyey–Greenstein phase function (SPEC.md §6a): p(cos θ) = (1 − g²) / (4π (1 + g² − 2g cos θ)^{3/2}),
// θ between the incoming light's propagation direction and the scattered direction, so
// g > 0 scatters forward; normalised over the sphere, mean cosine g. Sampling inverts its
// CDF exactly (pbrt-v4 `SampleHenyeyGreenstein`), so pdf = p.
#pragma once

#include <cmath>

#include <worldgen/core/math.h>
#include <worldgen/render/sampling.h>

namespace wg::render {

/// @brief p(cos θ) for asymmetry g ∈ (−1, 1).
inline float henyey_greenstein(float cos_theta, float g) {
  const float d = 1.0f + g * g - 2.0f * g * cos_theta;
  return (1.0f - g * g) / (4.0f * kPiF * d * std::sqrt(std::max(d, 1e-12f)));
}

/// @brief cos θ of a sample of HG with asymmetry g from u ∈ [0, 1).
inline float sample_henyey_greenstein_cos(float g, float u) {
  if (std::fabs(g) < 1e-3f) return 1.0f - 2.0f * u;
  const float s = (1.0f - g * g) / (1.0f + g - 2.0f * g * u);
  return std::clamp((1.0f + g * g - s * s) / (2.0f * g), -1.0f, 1.0f);
}

/// @brief Samples a scattered direction for light propagating along unit `d`; returns it
/// and sets `pdf` (= the phase value, per steradian).
inline Vec3f sample_henyey_greenstein(const Vec3f& d, float g, float u1, float u2, float& pdf) {
  const float c = sample_henyey_greenstein_cos(g, u1);
  const float s = std::sqrt(std::max(0.0f, 1.0f - c * c)), phi = 2.0f * kPiF * u2;
  const Frame f(d);
  pdf = henyey_greenstein(c, g);
  return normalize(f.to_world({s * std::cos(phi), s * std::sin(phi), c}));
}

}  // namespace wg::render
