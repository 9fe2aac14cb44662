// Materials as the renderer sees them (SPEC.md §6, §6a; SCENE-FORMAT [[material]]): a surface
// part (a BSDF mixing Lambert, a normalised Phong lobe, a mirror and a smooth dielectric,
// with kd + ks + kr + kt ≤ 1) and a medium part (σ_a, σ_s per unit density per RGB channel,
// Henyey–Greenstein g, emitted radiance L_e; emission enters as σ_a·L_e).
#pragma once

#include <worldgen/render/color.h>

namespace wg::render {

struct Material {
  Rgb color{0.8f, 0.8f, 0.8f};  ///< Lambertian albedo is color·kd
  float kd = 1, ks = 0, shininess = 32, kr = 0, kt = 0, ior = 1.5f;
  Rgb sigma_s{0, 0, 0}, sigma_a{0, 0, 0};  ///< per unit density, 1/m
  float g = 0;                              ///< Henyey–Greenstein asymmetry
  Rgb emission{0, 0, 0};                    ///< emitted radiance L_e of the medium

  Rgb sigma_t() const { return sigma_s + sigma_a; }
  bool has_medium() const { return max_channel(sigma_t()) > 0.0f; }
  bool has_specular() const { return kr > 0.0f || kt > 0.0f; }
  bool has_glossy_or_diffuse() const { return (kd > 0.0f && max_channel(color) > 0.0f) || ks > 0.0f; }
};

}  // namespace wg::render
