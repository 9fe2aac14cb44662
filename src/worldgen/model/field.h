// The interface between pure models and the generic baker in volume/ (STYLE.md: models are
// pure fields that know nothing of grids). A field is evaluated over blocks of 8×8×8 voxel
// centres: one virtual call per block, never per sample, and the model may share work along
// columns (the terrain computes its height once per column).
#pragma once

#include <cstdint>
#include <string_view>

#include <worldgen/core/math.h>

namespace wg::model {

/// @brief Element types, stored in the `type` grid (SCENE-FORMAT.md; extend upward).
enum class ElementType : int32_t { Air = 0, Soil = 1, Rock = 2, Water = 3, Cloud = 4, Snow = 5, Vegetation = 6 };
inline constexpr int kElementTypeCount = 7;

/// @brief Parses "air", "soil", "rock", "water", "cloud", "snow", "vegetation".
bool parse_element_type(std::string_view name, ElementType& out);
std::string_view element_type_name(ElementType t);

/// @brief Solids and liquids occupy space: a later element never replaces them (SPEC §1).
/// Clouds are media: overlapping clouds of two volumes both keep their density.
constexpr bool occupies(ElementType t) { return t != ElementType::Air && t != ElementType::Cloud; }
constexpr bool occupies(int32_t t) { return occupies(ElementType(t)); }

/// @brief One voxel's value V = (t, δ, m) of SPEC §1.
struct VoxelSample {
  float density = 0.0f;  ///< δ, ≥ 0; 0 means the voxel is not stored
  int32_t type = 0;      ///< ElementType
  int32_t material = 0;  ///< index into the scene's materials
  constexpr bool operator==(const VoxelSample&) const = default;
};

inline constexpr int kBlockDim = 8;                                   ///< OpenVDB leaf size
inline constexpr int kBlockVoxels = kBlockDim * kBlockDim * kBlockDim;
/// @brief Sample index inside a block: x major, z fastest (OpenVDB's leaf offset order).
constexpr int block_index(int i, int j, int k) { return (i * kBlockDim + j) * kBlockDim + k; }

/// @brief Voxel centres first + (i, j, k)·voxel for i, j, k in [0, 8).
struct Block {
  Vec3d first;       ///< world position of voxel (0, 0, 0)'s centre
  double voxel = 1;  ///< voxel edge, metres
  Box3d bounds() const {
    const Vec3d h(0.5 * voxel);
    return {first - h, first + Vec3d(voxel * (kBlockDim - 1)) + h};
  }
};

enum class BlockClass : uint8_t {
  Empty,    ///< every voxel is air (certain)
  Uniform,  ///< every voxel equals one sample (certain)
  Mixed,    ///< must be sampled
};

/// @brief A density/type/material field over world space.
class Field {
 public:
  virtual ~Field() = default;
  /// @brief Conservative classification of the voxels whose centres lie in `box`: Empty or
  /// Uniform only when certain. Cheap (no per-voxel work); used to skip space and to estimate
  /// memory before anything is allocated.
  virtual BlockClass classify(const Box3d& box, VoxelSample& uniform) const = 0;
  /// @brief The same for the voxels of `block` that lie in the lattice (`count` per axis,
  /// each ≤ 8). Fields that can be exact cheaply override it; the default asks classify().
  virtual BlockClass classify_block(const Block& block, const Vec3i& count, VoxelSample& uniform) const {
    const Box3d b = block.bounds();
    return classify({b.lo, b.lo + Vec3d(count) * block.voxel}, uniform);
  }
  /// @brief The 512 samples of a block, in block_index order. Pure and thread-safe.
  virtual void sample_block(const Block& block, VoxelSample* out) const = 0;
};

}  // namespace wg::model
