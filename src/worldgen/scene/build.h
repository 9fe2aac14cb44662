// Scene stage 3: instantiate the validated scene — load height maps, make the fields, estimate
// memory for every volume against world.memory_budget_mib, bake them in insertion order,
// write `DIR/<name>.vdb` (+ terrain meshes and height maps) all-or-nothing; above the budget,
// bake and write each volume brick by brick into `DIR/<name>/` (bricks.h).
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <worldgen/core/progress.h>
#include <worldgen/io/vdb_io.h>
#include <worldgen/scene/scene.h>
#include <worldgen/volume/volume.h>

namespace wg::scene {

/// @brief One volume made ready to bake.
struct VolumeInstance {
  const VolumeDesc* desc = nullptr;
  volume::Lattice lattice;
  std::unique_ptr<model::Field> field;
  const model::Terrain* terrain = nullptr;  ///< set for terrain volumes (meshes, height maps)
  volume::MemoryEstimate estimate;
};

struct VolumeReport {
  std::string name, kind;
  std::vector<std::string> files;
  uint64_t active_voxels = 0, leaf_nodes = 0, memory_bytes = 0, estimated_bytes = 0;
  double seconds = 0.0;
  uint64_t bricks = 0;  ///< bricked builds: the bricks written (memory_bytes is the largest's)
};

struct BuildReport {
  std::string scene;
  std::vector<VolumeReport> volumes;
  uint64_t estimated_bytes = 0;
  double seconds = 0.0;
  std::string to_json() const;
};

/// @brief The baked world: volumes in insertion order, with their instances.
struct World {
  std::vector<VolumeInstance> instances;
  std::vector<std::unique_ptr<volume::BakedVolume>> volumes;
};

/// @brief Loads inputs and makes every volume's field and lattice; estimates memory and, if
/// `refuse_over_budget`, throws BudgetError (naming each volume's share and what would fit)
/// above `world.memory_budget_mib`.
/// `estimate` false skips the estimate (it classifies every block of every volume).
std::vector<VolumeInstance> instantiate(const Scene& scene, bool refuse_over_budget = true, bool estimate = true);

/// @brief Throws instantiate()'s BudgetError where the instances' estimate exceeds the budget.
void check_budget(const Scene& scene, const std::vector<VolumeInstance>& instances);

/// @brief instantiate() then bake in insertion order (the priority rule across volumes).
World bake_world(const Scene& scene, const Progress& progress, BuildReport* report = nullptr);
/// @brief Bakes w.instances into w.volumes, in insertion order.
void bake_instances(World& w, const Progress& progress, BuildReport* report = nullptr);

struct BuildOptions {
  std::filesystem::path out_dir;
  std::optional<std::string> up_axis;  ///< overrides export.up_axis ("y" or "z")
  std::optional<bool> nanovdb;         ///< overrides export.nanovdb
  /// @brief Bake and write brick by brick (true) or whole in memory (false); unset: bricks
  /// exactly when the volumes' estimate exceeds world.memory_budget_mib.
  std::optional<bool> bricks;
  Progress progress;
  std::function<void(const std::string&)> log;  ///< one line per finished step
};

/// @brief `worldgen build`: bake and write every output; on any error nothing is left behind.
BuildReport build(const Scene& scene, const BuildOptions& options);

/// @brief Moves every file and folder of `staging` into `out`: a file by rename, a folder by
/// exchanging it with the one there (the old one is left in `staging`); a bricked volume's
/// folder removes that volume's old `.vdb` / `.nvdb`, and a `.vdb` its old brick folder.
void move_staged_into(const std::filesystem::path& staging, const std::filesystem::path& out);

/// @brief A terrain instance's meshes and height maps (what its [volume.output] asks for),
/// each written where `stage(file name)` says; nothing for other volumes.
void write_terrain_outputs(const Scene& scene, const VolumeInstance& inst, io::UpAxis up,
                           const std::function<std::filesystem::path(const std::string&)>& stage);

/// @brief The file metadata of volume `v`'s .vdb files: material names, kind, seed, version,
/// voxel size, the up axis.
io::VdbFileInfo volume_file_info(const Scene& scene, const VolumeDesc& v, io::UpAxis up);

}  // namespace wg::scene
