// .vdb files: one per volume with grids `density`, `type`, `material` and the scene's
// material names in the file metadata (SCENE-FORMAT.md "Command line").
#pragma once

#include <filesystem>
#include <map>
#include <memory>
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

/// @brief Dense grids made sparse (with the layout's world transform) and file metadata,
/// held for writing: made grid by grid in parallel when constructed, written by write() —
/// a call of its own, since OpenVDB writes a file on one thread and a caller may want to do
/// other work beside it. The values are copied: the DenseGrid arrays may go once it is made.
class DenseVdb {
 public:
  DenseVdb(const DenseLayout& layout, const std::vector<DenseGrid>& grids, const std::map<std::string, std::string>& meta);
  ~DenseVdb();
  DenseVdb(const DenseVdb&) = delete;
  DenseVdb& operator=(const DenseVdb&) = delete;

  /// @brief Writes the file atomically. Its UUID is derived from its contents, so that the
  /// same grids give the same bytes (OpenVDB would stamp a random one).
  void write(const std::filesystem::path& path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m;
};

/// @brief Human-readable summary of any .vdb file (grids, types, voxel counts, transforms,
/// metadata) for `worldgen info`. Throws InputError if it cannot be read.
std::string describe_vdb(const std::filesystem::path& path);

/// @brief A volume's `.vdb` read back: `density` (float) and, where present, `type` and
/// `material` (int32). Read in a child process (a corrupt or hostile file is an InputError
/// naming it; grids above `budget` bytes are refused before they are read).
class VdbVolumeFile {
 public:
  VdbVolumeFile(const std::filesystem::path& path, uint64_t budget);
  ~VdbVolumeFile();
  VdbVolumeFile(const VdbVolumeFile&) = delete;
  VdbVolumeFile& operator=(const VdbVolumeFile&) = delete;

  /// @brief The density's active voxels' index box [lo, hi) (empty: lo = hi = 0).
  void active_box(Vec3i& lo, Vec3i& hi) const;
  /// @brief The edge of a voxel, m, and the world position of voxel (0, 0, 0)'s centre, in
  /// the file's frame.
  double voxel_size() const;
  Vec3d index_origin() const;
  uint64_t active_voxels() const;
  /// @brief The voxels [lo, lo + dims) into arrays laid out over [out_lo, out_lo + out_dims)
  /// (x fastest; the box must lie inside it): density, type and material where the density is
  /// active, 0 elsewhere; any output may be null.
  void dense(const Vec3i& lo, const Vec3i& dims, const Vec3i& out_lo, const Vec3i& out_dims, float* density, int32_t* type,
             int32_t* material) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m;
};

}  // namespace wg::io
