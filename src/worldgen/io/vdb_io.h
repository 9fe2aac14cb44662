// .vdb files: one per volume with grids `density`, `type`, `material` and the scene's
// material names in the file metadata (SCENE-FORMAT.md "Command line").
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <worldgen/io/export.h>
#include <worldgen/volume/volume.h>

namespace wg::io {

struct VdbFileInfo {
  std::vector<std::string> materials;         ///< index → name, as in the `material` grid
  std::map<std::string, std::string> extra;   ///< more string metadata (kind, seed, version)
  UpAxis up = UpAxis::Y;                      ///< the grids' transform: y up (ours) or z up (Blender's)
};

/// @brief Writes the volume's three grids atomically. File metadata: `worldgen:materials`
/// (names joined by newlines), `worldgen:types` (type names by index), and `extra`.
void write_vdb(const std::filesystem::path& path, const volume::BakedVolume& v, const VdbFileInfo& info);

/// @brief The same three grids as NanoVDB (`.nvdb`, uncompressed, with their transforms and
/// names), atomically: what GPU renderers and NanoVDB's tools load directly.
void write_nvdb(const std::filesystem::path& path, const volume::BakedVolume& v, UpAxis up);

/// @brief The lattice of a dense set of grids: voxel (i, j, k) centred at
/// origin + (i + ½, j + ½, k + ½)·voxel, values at (k·ny + j)·nx + i.
struct DenseLayout {
  int nx = 0, ny = 0, nz = 0;
  double voxel = 1.0;
  Vec3d origin;
  UpAxis up = UpAxis::Y;  ///< the transform in the file's frame (vector values are the caller's to turn)
};

/// @brief One grid of a dense layout: float (components = 1) or vec3 (3, interleaved).
/// Voxels equal to `background` stay inactive (the grid is sparse) unless `all_active`.
struct DenseGrid {
  std::string name;
  int components = 1;
  const float* values = nullptr;
  bool fog = false;         ///< grid class fog volume (density-like, ≥ 0)
  bool all_active = false;  ///< every voxel active (temperature and the like)
  float background = 0.0f;
  std::map<std::string, std::string> meta;  ///< string metadata on the grid
};

/// @brief Writes the grids (with the layout's world transform) and file metadata `meta`
/// atomically. The file's UUID is derived from its contents, so that the same grids give
/// the same bytes (OpenVDB would stamp a random one).
void write_dense_vdb(const std::filesystem::path& path, const DenseLayout& layout, const std::vector<DenseGrid>& grids,
                     const std::map<std::string, std::string>& meta);

/// @brief Human-readable summary of any .vdb file (grids, types, voxel counts, transforms,
/// metadata) for `worldgen info`. Throws InputError if it cannot be read.
std::string describe_vdb(const std::filesystem::path& path);

}  // namespace wg::io
