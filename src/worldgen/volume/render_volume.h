// A baked volume made ready to render (SPEC.md §6): NanoVDB grids of density and of
// (type, material), walked along rays with NanoVDB's hierarchical DDA, which skips empty
// space node by node. Three parts with one job each:
//  - traversal: which cells a ray crosses (HDDA over the sparse tree);
//  - sampling: what is there — media segments (piecewise constant, or trilinear at the
//    midpoints of half voxels), point lookups for trackers (Reader), majorant grids;
//  - events: iso-surfaces of solid and water types (density 0.5, trilinear) crossed on the way.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include <worldgen/core/math.h>
#include <worldgen/volume/majorant.h>
#include <worldgen/volume/volume.h>

namespace wg::volume {

/// @brief How density is read between voxel centres. Trilinear lookups clamp indices to the
/// lattice (a medium ends at the lattice's box, at full value, as Mitsuba's gridvolume does).
enum class Filter { Nearest, Trilinear };

/// @brief A stretch of a ray [t0, t1] with constant density in one medium voxel (nearest),
/// or half a voxel sampled at its midpoint (trilinear), or one uniform tile.
struct MediumSegment {
  float t0, t1;
  float density;
  int32_t material;
  int32_t type;
};

/// @brief The first iso-surface crossing along a ray.
struct SurfaceCrossing {
  float t = 0.0f;
  Vec3f normal;           ///< unit, pointing out of the solid or water (−∇density)
  int32_t material = -1;  ///< -1: none
  int32_t type = 0;
  bool hit() const { return material >= 0; }
};

/// @brief Whether a type is a participating medium while rendering (cloud, water).
constexpr bool is_medium(int32_t type) { return type == int32_t(model::ElementType::Cloud) || type == int32_t(model::ElementType::Water); }
/// @brief Whether a type forms an iso-surface (solids and water).
constexpr bool is_surface(int32_t type) { return model::occupies(type); }

struct MarchOptions {
  bool water_medium = true;   ///< water voxels are media segments (raycast); else only clouds (volpath)
  bool find_surface = false;  ///< stop at the first iso-surface crossing
  bool inside_water = false;  ///< the ray starts in water: report leaving the water field, not entering it
  Filter filter = Filter::Nearest;
  /// optical_depth() only: one lookup per voxel — nearest densities, and a voxel of a solid
  /// type at density ≥ 0.5 blocks without finding the iso-surface (light caches, whose
  /// samples are blended over a few voxels anyway)
  bool coarse_blocking = false;
};

class RenderVolume {
 public:
  /// @brief Converts the volume's grids to NanoVDB (cost: one pass over the active voxels).
  explicit RenderVolume(const BakedVolume& volume);
  ~RenderVolume();
  RenderVolume(const RenderVolume&) = delete;
  RenderVolume& operator=(const RenderVolume&) = delete;

  /// @brief Bytes the NanoVDB copies of `volume` will take, estimated before converting.
  static uint64_t estimate_bytes(const BakedVolume& volume);
  /// @brief Bytes the NanoVDB copies take.
  uint64_t memory_bytes() const;

  const std::string& name() const { return m_name; }
  const Lattice& lattice() const { return m_lattice; }
  Box3d bounds() const { return m_lattice.bounds(); }
  bool has_media() const { return m_has_media; }
  bool has_clouds() const { return m_has_clouds; }
  bool has_surfaces() const { return m_has_surfaces; }

  /// @brief Marches o + t·d (d unit) over [tmin, tmax] ∩ the box. Appends the media segments
  /// in ray order to `segments` (may be null) and, with `find_surface`, stops at the first
  /// iso-surface crossing (entering a solid; entering water, or leaving it if
  /// `inside_water`), which it returns; segments end there too.
  SurfaceCrossing march(const Vec3f& o, const Vec3f& d, float tmin, float tmax, std::vector<MediumSegment>* segments,
                        const MarchOptions& options) const;

  /// @brief ∫ density·σ_t(material) dt per channel over [tmin, tmax] for shadow rays.
  /// `blocked` is set when the ray crosses an iso-surface as march() would find it (a
  /// solid; water too unless options.water_medium), which stops light.
  Vec3f optical_depth(const Vec3f& o, const Vec3f& d, float tmin, float tmax, const Vec3f* sigma_t_of_material,
                      const MarchOptions& options, bool& blocked) const;

  /// @brief Point lookups of the cloud medium for trackers; one per thread.
  class Reader {
   public:
    explicit Reader(const RenderVolume& v);
    ~Reader();
    Reader(Reader&&) noexcept;
    /// @brief Cloud density at world point p (0 outside the lattice or where no cloud is)
    /// and the material of the voxel it comes from (nearest, or the heaviest trilinear weight).
    float cloud(const Vec3f& p, Filter filter, int32_t& material) const;

   private:
    struct Impl;
    std::unique_ptr<Impl> m;
  };

  /// @brief A majorant grid of the cloud medium: cells of `cell_voxels` voxels (grown until
  /// the grid has at most `max_cells` cells) bounding density·sigma_max[material] under `filter`.
  MajorantGrid cloud_majorants(const float* sigma_max_of_material, size_t materials, Filter filter, int cell_voxels,
                               uint64_t max_cells) const;
  /// @brief Cells such a grid would have (for memory estimates before building it).
  static Vec3i majorant_dims(const Lattice& lattice, int cell_voxels, uint64_t max_cells, int& chosen_cell_voxels);

  /// @brief The material of every cloud voxel if there is one (all active voxels are cloud
  /// of it), else −1.
  int32_t only_cloud_material() const { return m_only_cloud_material; }
  /// @brief Writes the density of every lattice voxel (i, j, k) to out[(k·dims.y + j)·dims.x + i]
  /// (0 for air), for volumes of one cloud material; `out` must hold voxel_count() floats.
  void fill_dense(float* out) const;

  /// @brief Density and type of the voxel containing world point p.
  model::VoxelSample at(const Vec3d& p) const;
  /// @brief Calls fn(i, j, k) for every lattice voxel holding a medium (cloud or water).
  void for_each_medium_voxel(const std::function<void(const Vec3i&)>& fn) const;
  /// @brief Number of voxels holding a medium.
  uint64_t medium_voxel_count() const { return m_medium_voxels; }

  struct Impl;  ///< NanoVDB side, opaque outside render_volume.cpp

 private:
  std::unique_ptr<Impl> m;
  std::string m_name;
  Lattice m_lattice;
  bool m_has_media = false, m_has_clouds = false, m_has_surfaces = false;
  int32_t m_only_cloud_material = -1;  // ≥ 0: every active voxel is cloud of this material
  uint64_t m_medium_voxels = 0;
};

}  // namespace wg::volume
