// A height map as the terrain model reads it (SPEC.md §3, SCENE-FORMAT.md "Height maps").
// Only data: io/ fills it from images (OpenImageIO) and DEMs (GDAL).
#pragma once

#include <string>
#include <vector>

namespace wg::model {

struct HeightMap {
  int width = 0;              ///< columns, along +x
  int height = 0;             ///< rows, along +z (row 0 at the box's min.z)
  std::vector<float> texels;  ///< row-major, width × height
  bool metres = false;        ///< true for DEMs and float images (values in metres); false: integer image normalised to [0, 1]
  double texel_size_x = 0.0;  ///< metres per column from a DEM's georeferencing, 0 when unknown
  double texel_size_z = 0.0;  ///< metres per row, 0 when unknown
  std::string source;         ///< the file it came from, for messages

  float at(int i, int j) const { return texels[size_t(j) * size_t(width) + size_t(i)]; }
  float min_value() const;
  float max_value() const;
};

}  // namespace wg::model
