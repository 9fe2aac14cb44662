// Height map input: images through OpenImageIO (8/16-bit PNG, TIFF, EXR; integer images are
// normalised to [0, 1]) and DEMs through GDAL (GeoTIFF, SRTM .hgt, ASCII grids …; metres,
// with the texel size from the georeferencing). SCENE-FORMAT.md "Height maps".
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <worldgen/model/heightmap.h>

namespace wg::io {

/// @brief Reads a height map. GeoTIFFs with georeferencing and every non-image raster go
/// through GDAL; PNG/EXR/plain TIFF through OpenImageIO. Throws InputError naming the file.
model::HeightMap read_heightmap(const std::filesystem::path& path);

/// @brief Writes heights (row-major, nx × nz, row 0 at min.z) atomically: `.png` (and `.tif`
/// with bits = 16) as 16-bit normalised to [lo, hi] (stored in the file's metadata),
/// `.exr`/`.tif` as 32-bit float metres. `quantity` and `unit` name what the values are in the
/// metadata ("height", "m").
void write_heightmap(const std::filesystem::path& path, const std::vector<float>& heights, int nx, int nz,
                     const std::string& quantity = "height", const std::string& unit = "m", int bits = 32);

/// @brief A raster's place on the Earth: GDAL's affine geotransform (X = t0 + col·t1 + row·t2,
/// Y = t3 + col·t4 + row·t5) and its coordinate system as WKT.
struct Georeference {
  std::array<double, 6> transform{};
  std::string wkt;
  int width = 0, height = 0;  ///< the raster's size
};

/// @brief The georeference of a GDAL raster; nullopt for images and rasters without one.
std::optional<Georeference> read_georeference(const std::filesystem::path& path);

/// @brief Writes a GeoTIFF (row-major, width × height, row 0 first) with the georeference,
/// atomically: float32 (bits = 32), or uint16 (bits = 16) spanning [min, max] of the values
/// with the band's scale and offset set so that GDAL reads the values back.
void write_geotiff(const std::filesystem::path& path, const std::vector<float>& values, int width, int height, const Georeference& geo,
                   const std::string& description, int bits = 32);

}  // namespace wg::io
