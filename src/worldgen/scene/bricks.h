// Bricked builds (docs/decisions.md 61): a world whose volumes' estimate exceeds
// world.memory_budget_mib is baked and written brick by brick — boxes of whole OpenVDB leaves,
// 256 voxels on a side — so that memory is bounded by a brick and its writer, not by the world.
// Each brick is a complete `.vdb` (density, type, material) in the volume's own index space and
// transform; `DIR/<name>/bricks.toml` lists them. The union of a volume's bricks is the
// in-memory build's volume, voxel for voxel.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <worldgen/core/progress.h>
#include <worldgen/io/vdb_io.h>
#include <worldgen/volume/volume.h>

namespace wg::scene {

struct VolumeInstance;

/// @brief Blocks (8³ voxels) on a side of a brick by default: 256 voxels.
inline constexpr int kBrickBlocks = 32;

struct BrickEntry {
  Vec3i index;                 ///< the brick's position in the volume's grid of bricks
  volume::BlockRange blocks;   ///< the lattice blocks it covers (clipped to the lattice)
  std::string file;            ///< relative to the manifest's folder
  uint64_t active_voxels = 0;
  uint64_t leaf_nodes = 0;
  uint64_t file_bytes = 0;
};

/// @brief `DIR/<name>/bricks.toml`: one bricked volume.
struct BrickManifest {
  std::string volume, kind;
  std::string up_axis = "y";    ///< the files' frame (export.up_axis)
  volume::Lattice lattice;      ///< in the scene's frame (y up), as the in-memory volume's
  int brick_blocks = kBrickBlocks;
  uint64_t active_voxels = 0, leaf_nodes = 0;
  std::vector<BrickEntry> bricks;  ///< the bricks holding voxels, x major; absent ones are empty

  std::string to_toml() const;
  /// @brief The bricks a side of the volume has: ceil(blocks / brick_blocks).
  Vec3i brick_counts() const;
};

/// @brief Reads and checks a manifest: a wrong or missing key names the file, the key and the
/// allowed range (InputError); the brick files are not opened.
BrickManifest read_brick_manifest(const std::filesystem::path& path);

/// @brief `worldgen info` of a manifest: the volume as a whole, then its bricks, each brick's
/// file checked to exist with the recorded size.
std::string describe_bricks(const std::filesystem::path& path);

/// @brief The voxels [lo, lo + dims) of a bricked volume into dense arrays (x fastest; voxels
/// in no brick are 0), reading only the bricks that overlap the box, each in a child process
/// (a corrupt brick is an InputError naming it); any output may be null.
void read_bricks_dense(const std::filesystem::path& manifest, const Vec3i& lo, const Vec3i& dims, float* density, int32_t* type,
                       int32_t* material, uint64_t budget);

/// @brief Bricks per axis of a lattice cut into bricks of `brick_blocks` blocks a side.
Vec3i brick_counts(const volume::Lattice& lattice, int brick_blocks);

class BrickBaker;

/// @brief What write_brick() made of one brick.
struct BrickResult {
  std::optional<BrickEntry> entry;  ///< none where the brick holds no voxel (no file written)
  bool occupying = false;           ///< whether any of its voxels occupy (solid or liquid)
  uint64_t memory_bytes = 0;        ///< the baked brick's grids
};

/// @brief Bakes brick `index` of volume v and writes `dir/<name>_I_J_K.vdb` (and .nvdb): the
/// same bytes whichever process or machine does it, given the earlier volumes' occupancy.
BrickResult write_brick(const BrickBaker& baker, size_t v, const Vec3i& index, int brick_blocks, const io::VdbFileInfo& info,
                        bool nanovdb, const std::filesystem::path& dir, const Progress& progress);

/// @brief The manifest of volume `inst` from its bricks' entries (in any order: sorted x major).
BrickManifest make_manifest(const VolumeInstance& inst, const io::VdbFileInfo& info, int brick_blocks, std::vector<BrickEntry> entries);

/// @brief Bakes bricks of the volumes of one scene, in insertion order. A brick of volume v
/// applies the insertion priority of every earlier volume that holds occupying voxels: the
/// part of it the brick needs is baked again beside it (recursively), so no earlier volume
/// has to stay in memory whole.
class BrickBaker {
 public:
  explicit BrickBaker(const std::vector<VolumeInstance>& instances);
  /// @brief Volume v's voxels in `blocks` (v's earlier volumes must be finished()).
  std::unique_ptr<volume::BakedVolume> bake(size_t v, const volume::BlockRange& blocks, const Progress& progress) const;
  /// @brief Records that volume v is baked whole; `occupying`: whether any of its voxels occupy.
  void finished(size_t v, bool occupying);
  /// @brief Bytes one brick of `brick_blocks` blocks a side may take at most while baked
  /// and written (every block a leaf; the write's int32 grids; the earlier volumes' parts).
  uint64_t brick_bytes_bound(size_t v, int brick_blocks) const;
  /// @brief The size of volume v's bricks: 32 blocks (256 voxels) a side, halved while one
  /// brick's bound exceeds half of `budget`, 4 blocks at least.
  int brick_blocks_for(size_t v, uint64_t budget) const;
  const VolumeInstance& instance(size_t v) const;

 private:
  std::optional<volume::BlockRange> cover(size_t v, const volume::BlockRange& r, size_t u) const;
  const std::vector<VolumeInstance>& m_instances;
  std::vector<int8_t> m_occupying;  // per volume: -1 not baked yet, else 0 / 1
};

}  // namespace wg::scene
