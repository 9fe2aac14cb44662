// Isolated 3D cloud after Ebert (1997): implicit blobs, perturbed positions, turbulence blend.
// SPEC.md §5 (paper §2.2 second method).
//
//   F(r) = 1 − 3r²/b² (r ≤ b/3),  (3/2)(1 − r/b)² (b/3 ≤ r ≤ b),  0 beyond
//   P = V + a_n·Noise(V·f) + a_t·Turbulence(V·f)     (vector valued, a in metres)
//   δ1 = Σ_j F_j(|P − c_j|),  δ2 = Turbulence(V·f)
//   δ = (clamp(B·δ1 + (1 − B)·δ2, 0, 1) · Mδ)^k      where δ1 > 0 (see docs/decisions.md)
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <worldgen/model/field.h>
#include <worldgen/noise/perlin.h>

namespace wg::model {

struct Blob {
  Vec3d center;        ///< world position, m
  double radius = 1;   ///< b, radius of influence, m
};

/// @brief Ebert's field function F(r) for radius of influence b.
double blob_field(double r, double b);

struct CumulusParams {
  Box3d box;                            ///< the region box
  std::vector<Blob> blobs;              ///< `blobs`: explicit list; empty = random placement
  int clouds = 1;                       ///< `clouds`, separate clouds placed in the box, [1, 1000]
  int blob_count = 40;                  ///< `blob_count`, blobs per cloud, [1, 100000]
  double radius_min = 20.0;             ///< `radius[0]`, m, (0, ∞)
  double radius_max = 60.0;             ///< `radius[1]`, m, [radius_min, ∞)
  bool flat_base = true;                ///< `flat_base`: cut every cloud at the condensation level
  std::optional<double> base_height;    ///< `base_height`, world y of the flat base (default min.y + 10 % of the height)
  double noise_amplitude = 0.0;         ///< `noise_amplitude`, a_n, m, [0, 1e4]
  double turbulence_amplitude = 0.0;    ///< `turbulence_amplitude`, a_t, m, [0, 1e4]
  double noise_frequency = 1.0 / 40.0;  ///< `noise_frequency`, f, 1/m, (0, 1e3]
  int turbulence_octaves = 4;           ///< `turbulence_octaves`, [1, 12]
  double B = 0.8;                       ///< `B`, blend of implicit field and turbulence, [0, 1]
  double max_density = 1.0;             ///< `max_density`, Mδ, [0, 1e3]
  double k = 1.0;                       ///< `k`, contour sharpness exponent, [0.01, 16]
  int32_t material = 0;
  uint64_t seed = 0;                    ///< `seed` (default: derived from world.seed and the volume name)

  void validate() const;
};

class Cumulus final : public Field {
 public:
  explicit Cumulus(const CumulusParams& params);
  const CumulusParams& params() const { return m_params; }
  /// @brief The blobs in use: the explicit list or the seeded placement.
  const std::vector<Blob>& blobs() const { return m_blobs; }
  double base_height() const { return m_base; }

  /// @brief δ at a world point.
  float density(const Vec3d& p) const;

  BlockClass classify(const Box3d& box, VoxelSample& uniform) const override;
  void sample_block(const Block& block, VoxelSample* out) const override;

 private:
  void place_blobs();
  float evaluate(const Vec3d& v, std::span<const Blob> blobs) const;
  // δ from the perturbed position P and δ2 = Turbulence(V): blob sum, blend, Mδ, k
  float shape(const Vec3d& P, double turbulence, std::span<const Blob> blobs) const;

  CumulusParams m_params;
  noise::Perlin m_perlin;
  std::vector<Blob> m_blobs;
  double m_base = -1e300;
  double m_displacement = 0;  // bound on |P − V|
};

}  // namespace wg::model
