// A baked volume made ready to render (SPEC.md §6): NanoVDB grids of density and of
// (type, material), marched voxel by voxel along rays with NanoVDB's hierarchical DDA, which
// skips empty space node by node. Media (cloud, water) come out as piecewise-constant
// segments — the exact per-voxel integrals are the caller's; solid and water types also
// form iso-surfaces (density 0.5, trilinear) found during the same march.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <worldgen/core/math.h>
#include <worldgen/volume/volume.h>

namespace wg::volume {

/// @brief A stretch of a ray [t0, t1] inside one voxel (or one uniform tile) of a medium.
struct MediumSegment {
  float t0, t1;
  float density;
  int32_t material;
  int32_t type;
};

/// @brief The first entering crossing of an iso-surface along a ray.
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

class RenderVolume {
 public:
  /// @brief Converts the volume's grids to NanoVDB (cost: one pass over the active voxels).
  explicit RenderVolume(const BakedVolume& volume);
  ~RenderVolume();
  RenderVolume(const RenderVolume&) = delete;
  RenderVolume& operator=(const RenderVolume&) = delete;

  const std::string& name() const { return m_name; }
  const Lattice& lattice() const { return m_lattice; }
  Box3d bounds() const { return m_lattice.bounds(); }
  bool has_media() const { return m_has_media; }
  bool has_surfaces() const { return m_has_surfaces; }

  /// @brief Marches o + t·d (d unit) over [tmin, tmax] ∩ the box. Appends the media segments
  /// in ray order to `segments` (may be null) and, if `find_surface`, stops at the first
  /// entering iso-surface crossing, which it returns; segments end there too.
  SurfaceCrossing march(const Vec3f& o, const Vec3f& d, float tmin, float tmax, std::vector<MediumSegment>* segments,
                        bool find_surface) const;

  /// @brief ∫ Σ density·σ_t(material) dt over [tmin, tmax] for shadow rays; `blocked` is set
  /// when the ray meets a solid voxel (density ≥ 0.5 of a solid type), which stops light.
  float optical_depth(const Vec3f& o, const Vec3f& d, float tmin, float tmax, const float* sigma_t_of_material,
                      bool& blocked) const;

  /// @brief Density and type of the voxel containing world point p.
  model::VoxelSample at(const Vec3d& p) const;
  /// @brief Calls fn(i, j, k) for every lattice voxel holding a medium (cloud or water).
  void for_each_medium_voxel(const std::function<void(const Vec3i&)>& fn) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m;
  std::string m_name;
  Lattice m_lattice;
  bool m_has_media = false, m_has_surfaces = false;
};

}  // namespace wg::volume
