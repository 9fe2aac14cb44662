// Baked volumes: sparse OpenVDB grids over a box's voxel lattice (only occupied voxels stored,
// uniform blocks as tiles), written as `density` (float), `type` (int32) and `material`
// (int32); in memory the type and material are one 16-bit code into the volume's table of
// classes (6 bytes a voxel, not 12). This header keeps OpenVDB out of every translation unit
// that includes it.
#pragma once

#include <compare>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include <worldgen/core/math.h>
#include <worldgen/core/progress.h>
#include <worldgen/model/field.h>

namespace wg::volume {

/// @brief A regular lattice over a box: voxel (i, j, k) has its centre at
/// origin + (i + ½, j + ½, k + ½)·voxel, for 0 ≤ i < dims.x etc.
struct Lattice {
  Vec3d origin;        ///< the box's min corner, m
  double voxel = 1.0;  ///< edge, m
  Vec3i dims;          ///< voxel counts, ceil(extent / voxel)

  /// @brief Covers `box` with voxels of edge `voxel` (the last layer may overhang max).
  static Lattice fit(const Box3d& box, double voxel);
  Vec3d center(int i, int j, int k) const { return origin + (Vec3d(i, j, k) + Vec3d(0.5)) * voxel; }
  Box3d bounds() const { return {origin, origin + Vec3d(dims) * voxel}; }
  uint64_t voxel_count() const { return uint64_t(dims.x) * uint64_t(dims.y) * uint64_t(dims.z); }
  /// @brief The voxel containing world point p (may lie outside dims).
  Vec3i index_of(const Vec3d& p) const;
  bool inside(const Vec3i& c) const { return c.x >= 0 && c.y >= 0 && c.z >= 0 && c.x < dims.x && c.y < dims.y && c.z < dims.z; }
};

/// @brief Bytes the baked grids will take at most, counted before anything is allocated.
struct MemoryEstimate {
  uint64_t mixed_blocks = 0;    ///< 8³ blocks that get leaf nodes
  uint64_t uniform_blocks = 0;  ///< 8³ blocks stored as tiles
  uint64_t bytes = 0;
};

/// @brief A voxel's (type, material) pair: what a code of a baked volume stands for.
struct VoxelClass {
  int32_t type = 0;      ///< ElementType
  int32_t material = 0;  ///< index into the scene's materials
  constexpr auto operator<=>(const VoxelClass&) const = default;
};

struct BakeStats {
  uint64_t active_voxels = 0;  ///< voxels stored as leaf values (tiles counted by their voxels)
  uint64_t leaf_nodes = 0;
  uint64_t memory_bytes = 0;   ///< OpenVDB's memUsage() of the density and code grids
  double seconds = 0.0;
};

struct Grids;  // OpenVDB grids, defined in grids_impl.h (volume/ and io/ only)

/// @brief One baked element volume in world space.
class BakedVolume {
 public:
  BakedVolume(std::string name, const Lattice& lattice, std::shared_ptr<Grids> grids, const BakeStats& stats);
  ~BakedVolume();

  const std::string& name() const { return m_name; }
  const Lattice& lattice() const { return m_lattice; }
  const BakeStats& stats() const { return m_stats; }
  const Grids& grids() const { return *m_grids; }
  std::shared_ptr<const Grids> shared_grids() const { return m_grids; }
  /// @brief The volume's (type, material) classes, what its codes index: code 0 (0, 0) for
  /// voxels not stored, then those of the stored voxels, sorted.
  std::span<const VoxelClass> classes() const;

  /// @brief Value of the voxel (i, j, k); air where nothing is stored.
  model::VoxelSample at_index(const Vec3i& ijk) const;
  /// @brief Value of the voxel containing world point p (nearest voxel centre).
  model::VoxelSample at(const Vec3d& p) const { return at_index(m_lattice.index_of(p)); }
  /// @brief Dense copy of the voxels [lo, lo + dims) (index space; may reach outside the
  /// lattice, where air is written), x fastest then y then z; any output may be null.
  void dense(const Vec3i& lo, const Vec3i& dims, float* density, int32_t* type, int32_t* material) const;
  /// @brief Visits every stored voxel (tiles expanded), in a deterministic order.
  void for_each_active(const std::function<void(const Vec3i&, const model::VoxelSample&)>& fn) const;
  /// @brief Whether any stored voxel occupies space (solid/liquid): used for priority.
  bool has_occupying() const { return m_has_occupying; }

 private:
  std::string m_name;
  Lattice m_lattice;
  std::shared_ptr<Grids> m_grids;
  BakeStats m_stats;
  bool m_has_occupying = false;
};

/// @brief A box of whole blocks (8³ voxels, one OpenVDB leaf each) of a lattice: the blocks
/// b with lo ≤ b < hi on every axis. A brick of a bricked build.
struct BlockRange {
  Vec3i lo, hi;
};

/// @brief Blocks per axis of a lattice: ceil(dims / 8).
Vec3i block_counts(const Lattice& lattice);

/// @brief Classifies every block of the lattice, or of `blocks` only (no allocation of grids),
/// and returns the memory the bake will need. Cost: one Field::classify per 8³ block.
MemoryEstimate estimate_memory(const model::Field& field, const Lattice& lattice, const std::optional<BlockRange>& blocks = {});

struct BakeOptions {
  std::string name;            ///< the volume's name (progress stage, grid metadata)
  Progress progress;           ///< report/cancel hooks
  /// @brief Bake these blocks only (a brick): its voxels are the whole bake's, at the same
  /// indices of the same lattice, bit for bit; the rest of the lattice stays empty.
  std::optional<BlockRange> blocks = std::nullopt;
};

/// @brief Bakes `field` over `lattice` in parallel (TBB). Insertion priority: a voxel whose
/// centre lies in an occupying (solid or liquid) voxel of any `earlier` volume stays air.
/// Deterministic whatever the thread count. Throws wg::Cancelled if cancelled.
std::unique_ptr<BakedVolume> bake(const model::Field& field, const Lattice& lattice,
                                  std::span<const BakedVolume* const> earlier, const BakeOptions& options);

}  // namespace wg::volume
