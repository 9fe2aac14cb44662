// Surface scattering (SPEC.md §6a): a material's BSDF at a shading point, as a weighted mix
//   f = kd·color/π  +  ks·(n+2)/(2π)·cos^n α  +  kr·mirror  +  kt·smooth dielectric (Fresnel),
// α the angle between wi and the mirror direction of wo. kd + ks + kr + kt ≤ 1 keeps it
// energy-conserving. Directions point away from the surface (wo toward the viewer); eval()
// returns f·|cos θ_i|, as Mitsuba's BSDF::eval does. Transmission scales radiance by 1/η²
// (radiance, not importance, is transported).
#pragma once

#include <worldgen/core/math.h>
#include <worldgen/render/color.h>
#include <worldgen/render/material.h>
#include <worldgen/render/sampling.h>

namespace wg::render {

/// @brief Unpolarised Fresnel reflectance of a smooth dielectric; cos_i ≥ 0 on the incident
/// side, eta = n_transmitted / n_incident. 1 under total internal reflection.
float fresnel_dielectric(float cos_i, float eta);

struct BsdfSample {
  Vec3f wi;
  Rgb weight;         ///< f·|cos θ_i| / pdf (delta lobes: the lobe's weight over its choice probability)
  float pdf = 0;      ///< solid-angle pdf (non-delta), or the lobe choice probability (delta)
  bool delta = false;
  bool transmission = false;
};

class Bsdf {
 public:
  /// @brief The BSDF of `m` at a point whose outward geometric normal is `n` (unit), seen
  /// along `wo` (unit, away from the surface). Two-sided except the dielectric, whose
  /// inside is the side opposite to n.
  Bsdf(const Material& m, const Vec3f& n, const Vec3f& wo);

  /// @brief f(wo, wi)·|cos θ_i| of the non-delta lobes.
  Rgb eval(const Vec3f& wi) const;
  /// @brief The solid-angle pdf with which sample() draws wi (non-delta lobes only).
  float pdf(const Vec3f& wi) const;
  /// @brief Chooses a lobe with u_lobe, then a direction with (u1, u2). Returns false for
  /// no sample (black material, direction below the surface).
  bool sample(float u_lobe, float u1, float u2, BsdfSample& out) const;

  bool has_non_delta() const { return m_wd + m_ws > 0.0f; }
  bool has_delta() const { return m_wr + m_wt > 0.0f; }
  /// @brief The normal facing wo.
  const Vec3f& facing_normal() const { return m_nf; }
  bool entering() const { return m_entering; }
  float eta() const { return m_eta; }  ///< n_other / n_this side for a dielectric

  /// @brief Specular lobes for Whitted tracing: the mirror direction with its weight
  /// (kr + kt·F) and, if there is transmission, the refracted direction with kt·(1 − F)/η².
  void specular_lobes(Vec3f& reflect_dir, Rgb& reflect_weight, Vec3f& refract_dir, Rgb& refract_weight) const;

 private:
  float phong(const Vec3f& wi) const;  // cos^n α for wi above the surface, else 0

  const Material& m_m;
  Vec3f m_wo, m_nf, m_r;
  float m_cos_o = 0;
  bool m_entering = true;
  float m_eta = 1;
  // lobe choice weights (unnormalised) and their sum
  float m_wd = 0, m_ws = 0, m_wr = 0, m_wt = 0, m_w = 0;
};

/// @brief Refracts wo (away from the surface, on the side of nf) through a surface of
/// relative index eta = n_t / n_i; false under total internal reflection.
bool refract(const Vec3f& wo, const Vec3f& nf, float eta, Vec3f& wt);
inline Vec3f reflect(const Vec3f& wo, const Vec3f& n) { return n * (2.0f * dot(wo, n)) - wo; }

}  // namespace wg::render
