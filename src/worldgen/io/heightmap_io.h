// Height map input: images through OpenImageIO (8/16-bit PNG, TIFF, EXR; integer images are
// normalised to [0, 1]) and DEMs through GDAL (GeoTIFF, SRTM .hgt, ASCII grids …; metres,
// with the texel size from the georeferencing). SCENE-FORMAT.md "Height maps".
#pragma once

#include <filesystem>

#include <worldgen/model/heightmap.h>

namespace wg::io {

/// @brief Reads a height map. GeoTIFFs with georeferencing and every non-image raster go
/// through GDAL; PNG/EXR/plain TIFF through OpenImageIO. Throws InputError naming the file.
model::HeightMap read_heightmap(const std::filesystem::path& path);

/// @brief Writes heights (row-major, nx × nz, row 0 at min.z) atomically: `.png` as 16-bit
/// normalised to [lo, hi] (stored in the file's metadata), `.exr`/`.tif` as 32-bit float metres.
void write_heightmap(const std::filesystem::path& path, const std::vector<float>& heights, int nx, int nz);

}  // namespace wg::io
