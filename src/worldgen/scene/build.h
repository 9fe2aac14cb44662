// Scene stage 3: instantiate the validated scene — load height maps, make the fields, estimate
// memory for every volume against world.memory_budget_mib, bake them in insertion order,
// write `DIR/<name>.vdb` (+ terrain meshes and height maps) all-or-nothing.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <worldgen/core/progress.h>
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

/// @brief Loads inputs and makes every volume's field and lattice; estimates memory and
/// throws BudgetError (naming each volume's share) above `world.memory_budget_mib`.
std::vector<VolumeInstance> instantiate(const Scene& scene);

/// @brief instantiate() then bake in insertion order (the priority rule across volumes).
World bake_world(const Scene& scene, const Progress& progress, BuildReport* report = nullptr);

struct BuildOptions {
  std::filesystem::path out_dir;
  std::optional<std::string> up_axis;  ///< overrides export.up_axis ("y" or "z")
  std::optional<bool> nanovdb;         ///< overrides export.nanovdb
  Progress progress;
  std::function<void(const std::string&)> log;  ///< one line per finished step
};

/// @brief `worldgen build`: bake and write every output; on any error nothing is left behind.
BuildReport build(const Scene& scene, const BuildOptions& options);

}  // namespace wg::scene
