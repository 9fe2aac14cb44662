// Terrain: a height map plus the paper's steepness-weighted hybrid multifractal detail.
// SPEC.md §3 (paper §2.1); the readings are in docs/decisions.md.
//
//   g(x, z) = 1 − |N_y| / |N|, N = Du × Dv from central differences, bilinear, × gradient_weight
//   H(x, z) = h(x, z) + amplitude · (detail(x/sx, z/sz; g) − E[detail | g]) / σ₀
// with sx, sz the texel spacing (the first octave is at the texel frequency) and σ₀ the
// detail's standard deviation on flat ground, so `amplitude` is the RMS relief added there.
// A voxel's ground density is its signed distance to H's tangent plane, as a linear ramp
// kRampVoxels voxels long across the surface (docs/decisions.md 7):
//   density = clamp(0.5 + d / (kRampVoxels·voxel), 0, 1),  d = (H − y) / sqrt(1 + |∇H|²)
// with ∇H from central differences of H over 2·voxel, so the trilinear 0.5 iso-surface is H
// at any slope.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <worldgen/core/math.h>
#include <worldgen/core/mesh.h>
#include <worldgen/model/field.h>
#include <worldgen/model/heightmap.h>
#include <worldgen/noise/fractal.h>

namespace wg::model {

/// @brief First matching rule sets a surface column's type and material (`[[volume.rule]]`).
struct MaterialRule {
  ElementType type = ElementType::Soil;  ///< `type`
  int32_t material = 0;                  ///< `material` (resolved to an index)
  double altitude_min = -std::numeric_limits<double>::infinity();  ///< `altitude[0]`, world y of the surface, m
  double altitude_max = std::numeric_limits<double>::infinity();   ///< `altitude[1]`
  double slope_min = 0.0;   ///< `slope[0]`, degrees, [0, 90]
  double slope_max = 90.0;  ///< `slope[1]`
  bool matches(double altitude, double slope_deg) const {
    return altitude >= altitude_min && altitude <= altitude_max && slope_deg >= slope_min && slope_deg <= slope_max;
  }
};

struct TerrainParams {
  Box3d box;                          ///< the volume's box; the map spans its x–z rectangle
  double height_scale = 1.0;          ///< `height_scale`, metres per unit of (h − datum), [0, 1e5]
  std::optional<double> datum;        ///< `datum`; default 0 (integer images) or the map's minimum
  std::optional<double> water_level;  ///< `water_level`, world y, m; none = no water
  noise::FractalParams detail{.kind = noise::FractalKind::HybridMultifractal, .octaves = 6, .lacunarity = 2.0,
                              .H = 0.8, .offset = 0.7};  ///< `detail` table; frequency in cycles per texel
  double gradient_weight = 1.0;  ///< `detail.gradient_weight`, multiplies g, [0, 10]
  double amplitude = 0.0;        ///< `detail.amplitude`, RMS detail on flat ground, m, [0, 1e4]
  double surface_depth = 10.0;   ///< `surface_depth`, m of rule material above the bedrock, [0, 1e4]
  std::vector<MaterialRule> rules;
  MaterialRule fallback{};                      ///< used where no rule matches (the volume's `material`)
  ElementType bedrock_type = ElementType::Rock;  ///< below surface_depth
  int32_t bedrock_material = 0;
  int32_t water_material = 0;
  uint64_t seed = 0;

  void validate() const;
};

using wg::TriangleMesh;

class Terrain final : public Field {
 public:
  /// @brief Length of the density ramp along the surface normal, in voxels: the two voxel
  /// centres that bracket a plane along a lattice axis are then never clamped.
  static constexpr double kRampVoxels = 2.0;

  Terrain(const HeightMap& map, const TerrainParams& params);

  const TerrainParams& params() const { return m_params; }
  double texel_size_x() const { return m_sx; }
  double texel_size_z() const { return m_sz; }
  int map_width() const { return m_w; }
  int map_height() const { return m_h; }

  /// @brief World height of texel (i, j): min.y + height_scale·(h − datum).
  double texel_height(int i, int j) const { return m_heights[idx(i, j)]; }
  /// @brief The map's surface, bilinear between texel centres (clamped at the border).
  double map_height(double x, double z) const;
  /// @brief Steepness coefficient g times gradient_weight, bilinear.
  double steepness(double x, double z) const;
  /// @brief Ground slope of the map, degrees, bilinear between texels.
  double slope_degrees(double x, double z) const;
  /// @brief The centred, normalised detail term (without amplitude).
  double detail(double x, double z) const;
  /// @brief H(x, z), the final surface.
  double height(double x, double z) const;
  /// @brief E[detail | g], the centring table, for tests.
  double detail_mean(double g) const;
  double detail_sigma0() const { return m_sigma0; }
  /// @brief A guaranteed range of H over the map (used to skip empty blocks).
  double min_height() const { return m_bound_lo; }
  double max_height() const { return m_bound_hi; }

  /// @brief Rule that applies at a surface point (type, material).
  const MaterialRule& rule_at(double altitude, double slope_deg) const;

  /// @brief Regular-grid mesh of H over the box's x–z rectangle, `spacing` metres apart.
  TriangleMesh mesh(double spacing) const;
  /// @brief H sampled at the centres of an nx × nz grid over the x–z rectangle (row 0 at min.z).
  std::vector<float> sample_heights(int nx, int nz) const;

  BlockClass classify(const Box3d& box, VoxelSample& uniform) const override;
  /// @brief Exact for blocks the bounds leave undecided: the surface at its columns (and, near
  /// it, their one-column border) decides; Mixed where that leaves a doubt.
  BlockClass classify_block(const Block& block, const Vec3i& count, VoxelSample& uniform) const override;
  void sample_block(const Block& block, VoxelSample* out) const override;

 private:
  size_t idx(int i, int j) const { return size_t(j) * size_t(m_w) + size_t(i); }
  template <typename F> double bilinear(const std::vector<F>& v, double x, double z) const;
  // over texels: the map's range (lo, hi), its steepest step to the next texel along x, z
  // (m/m), the detail's guaranteed range (dlo, dhi, × amplitude)
  struct TileRange {
    double lo, hi, dx, dz, dlo, dhi;
  };
  TileRange range_over(const Box3d& box) const;  // over the texels that reach the box's x–z rectangle
  // over a box's columns and their border: H's range, the most H changes by over a voxel
  // along x and z, and voxel·sqrt(1 + |∇H|²) at most
  struct SurfaceBound {
    double lo = 0, hi = 0, step_x = 0, step_z = 0, voxel_norm = 0;
  };
  SurfaceBound surface_bound(const Box3d& box, double voxel) const;
  BlockClass classify_bounds(const Box3d& box, double voxel, const SurfaceBound& b, VoxelSample& uniform) const;
  void detail_coords(double x, double z, float& u, float& v) const;  // world → the detail's lattice
  // what sample_block and classify_block read, per column (x major): H and the ramp's
  // vertical length kRampVoxels·voxel·sqrt(1 + |∇H|²) (or a bound of it); the voxels' y
  struct Columns {
    double H[kBlockDim * kBlockDim];
    double ramp[kBlockDim * kBlockDim];
    double y[kBlockDim];
  };
  // H at N columns (N a multiple of 16), the detail in one batched call
  template <int N> void heights_at(const double (&x)[N], const double (&z)[N], double (&H)[N]) const;
  void inner_columns(const Block& block, Columns& c) const;  // H and y
  void exact_ramps(const Block& block, Columns& c) const;    // the ramps, from H and the border columns
  BlockClass decide(const Columns& c, const Vec3i& count, double voxel, VoxelSample& uniform) const;

  TerrainParams m_params;
  int m_w = 0, m_h = 0;
  double m_sx = 1, m_sz = 1;
  std::vector<double> m_heights;  // world metres per texel
  std::vector<float> m_g;         // steepness × weight per texel
  std::vector<float> m_slope;     // degrees per texel
  noise::Fractal m_fractal;
  std::vector<double> m_mean_table;  // E[detail | g] at g = k·gmax/(N−1)
  double m_gmax = 0, m_sigma0 = 1;
  double m_detail_lo = 0, m_detail_hi = 0;  // bound of the centred, normalised detail × amplitude
  double m_bound_lo = 0, m_bound_hi = 0;
  // per tile of kTile × kTile texels, for classify()
  static constexpr int kTile = 8;
  int m_tw = 0, m_th = 0;
  std::vector<TileRange> m_tiles;
};

}  // namespace wg::model
