// A field read from an existing OpenVDB float grid (`kind = "vdb"`), resampled onto the
// volume's lattice by the generic baker (so the insertion priority holds for it too).
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <worldgen/model/field.h>

namespace wg::volume {

struct VdbFieldParams {
  std::filesystem::path file;  ///< `file`
  std::string grid = "density";  ///< `grid`, a float grid's name
  std::optional<Box3d> fit;    ///< `fit = true`: the grid's active bounding box is mapped onto this box
  double scale = 1.0;          ///< `scale`, multiplies the grid's values, [0, 1e6]
  model::ElementType type = model::ElementType::Cloud;  ///< `type`
  int32_t material = 0;
  uint64_t memory_budget = 0;  ///< bytes the grid may take in memory (world.memory_budget_mib); 0: no bound
  /// where `file` is a bricked build's manifest (bricks.toml): its brick files, whose grids
  /// hold disjoint leaves of one lattice and are read as one grid
  std::vector<std::filesystem::path> bricks;
};

/// @brief Opens the file and reads the grid (trilinear sampling) in a child process, so that
/// a corrupt file cannot take the caller down; with `bricks`, every brick's grid in turn,
/// merged into one (their transforms must agree; the budget holds for the whole). Throws InputError naming the file when it is
/// missing, corrupt or unreadable, lacks the grid, the grid is not float or exceeds the budget.
std::unique_ptr<model::Field> load_vdb_field(const VdbFieldParams& params);

}  // namespace wg::volume
