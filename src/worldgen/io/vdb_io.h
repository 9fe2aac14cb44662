// .vdb files: one per volume with grids `density`, `type`, `material` and the scene's
// material names in the file metadata (SCENE-FORMAT.md "Command line").
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <worldgen/volume/volume.h>

namespace wg::io {

struct VdbFileInfo {
  std::vector<std::string> materials;         ///< index → name, as in the `material` grid
  std::map<std::string, std::string> extra;   ///< more string metadata (kind, seed, version)
};

/// @brief Writes the volume's three grids atomically. File metadata: `worldgen:materials`
/// (names joined by newlines), `worldgen:types` (type names by index), and `extra`.
void write_vdb(const std::filesystem::path& path, const volume::BakedVolume& v, const VdbFileInfo& info);

/// @brief Human-readable summary of any .vdb file (grids, types, voxel counts, transforms,
/// metadata) for `worldgen info`. Throws InputError if it cannot be read.
std::string describe_vdb(const std::filesystem::path& path);

}  // namespace wg::io
