// Cloud layer: a fuzzy slab in three horizontal zones (SPEC.md §4, paper §2.2 first method).
//
//   central zone:  δ = D · max(fBm(p) + coverage, 0)
//   outer zones:   δ = D · (s / ΔZ)^n · max(fBm(p) + coverage, 0) · noise01(p')
// s the distance to the zone's outer face (0 at the layer's edge, ΔZ where the central zone
// begins), n per zone, noise01 = (noise + 1)/2 on a decorrelated domain p'.
#pragma once

#include <cstdint>

#include <worldgen/model/field.h>
#include <worldgen/noise/fractal.h>

namespace wg::model {

struct CloudLayerParams {
  Box3d box;              ///< the volume's box; the layer spans its x–z rectangle
  double y0 = 0.0;        ///< `y0`, bottom of the layer, world y, m (default: box min.y)
  double y1 = 0.0;        ///< `y1`, top of the layer, world y, m (default: box max.y)
  double lower = 0.0;     ///< `lower`, ΔZ_l, lower fuzzy zone thickness, m, [0, y1 − y0]
  double upper = 0.0;     ///< `upper`, ΔZ_u, upper fuzzy zone thickness, m, [0, y1 − y0 − lower]
  double n_lower = 1.0;   ///< `n_lower`, falloff exponent of the lower zone, [0, 16]
  double n_upper = 1.0;   ///< `n_upper`, falloff exponent of the upper zone, [0, 16]
  double coverage = 0.0;  ///< `coverage`, bias added to fBm before clamping, [−2, 2]
  double density = 1.0;   ///< `density`, D, density scale, [0, 1e3]
  double edge_falloff = 0.0;  ///< `edge_falloff`, m: density fades to 0 over this distance from the box's sides, [0, 1e6]
  noise::FractalParams fbm{.kind = noise::FractalKind::Fbm, .octaves = 6, .lacunarity = 2.0, .H = 0.5,
                           .frequency = 1.0 / 500.0};  ///< `fbm` table (frequency in 1/m)
  int32_t material = 0;
  uint64_t seed = 0;

  void validate() const;
};

class CloudLayer final : public Field {
 public:
  explicit CloudLayer(const CloudLayerParams& params);
  const CloudLayerParams& params() const { return m_params; }

  /// @brief δ at a world point (0 outside [y0, y1] and outside the box).
  float density(const Vec3d& p) const;
  /// @brief The zone factor (s/ΔZ)^n·(noise01 or 1) without fBm: for tests and docs.
  double zone_factor(double y) const;

  BlockClass classify(const Box3d& box, VoxelSample& uniform) const override;
  void sample_block(const Block& block, VoxelSample* out) const override;

 private:
  float from_fbm(const Vec3d& p, float fbm) const;  // the zones applied to an fBm value
  double zone(double y, bool& outer) const;         // (s/ΔZ)^n, and whether y is in an outer zone

  CloudLayerParams m_params;
  noise::Fractal m_fbm;
  noise::Perlin m_perlin01;
};

}  // namespace wg::model
