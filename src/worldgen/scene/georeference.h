// Where a raster the scene layer writes (a height map, a precipitation map) lies on the
// Earth: that of the first terrain made from a georeferenced DEM, the terrain's box spanning
// the DEM's columns and rows. Internal to scene/ (it speaks io's Georeference).
#pragma once

#include <optional>
#include <vector>

#include <worldgen/io/heightmap_io.h>
#include <worldgen/scene/build.h>

namespace wg::scene {

/// @brief The georeference of a raster whose pixel (0, 0) has its min corner at scene point
/// `origin` (x, z used) and whose pixels are `spacing` m on a side along x (columns) and z
/// (rows); nullopt where no terrain comes from a georeferenced DEM.
std::optional<io::Georeference> terrain_georeference(const std::vector<VolumeInstance>& instances, const Vec3d& origin, double spacing);
/// @brief The same for one volume (nullopt unless it is a terrain from a georeferenced DEM).
std::optional<io::Georeference> terrain_georeference(const VolumeInstance& inst, const Vec3d& origin, double spacing);

}  // namespace wg::scene
