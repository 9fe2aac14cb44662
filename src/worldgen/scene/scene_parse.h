// Internal to scene/: pieces shared by the parsers of scene.cpp and scene_volumes.cpp.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <worldgen/scene/scene.h>
#include <worldgen/scene/toml_reader.h>

namespace wg::scene {

/// @brief The documented built-in materials (cloud, water, ground, rock), or nullopt.
std::optional<MaterialDesc> builtin_material(const std::string& name);

/// @brief Resolves material names to indices, adding the documented built-in defaults
/// (cloud, water, ground, rock) when a volume's default names one the file lacks.
struct MaterialTable {
  Scene& scene;
  int32_t resolve(TomlReader& r, std::string_view key, const std::string& default_name);
};

VolumeDesc parse_volume(TomlReader& r, MaterialTable& mt, const std::filesystem::path& dir, uint64_t world_seed);

}  // namespace wg::scene
