// Height maps made in code for the tests of model/, volume/ and scene/.
#pragma once

#include <cmath>

#include <worldgen/model/heightmap.h>

namespace wg::model::testing {

/// @brief A smooth map in metres: a few long sine waves, heights in [0, ~2·amp].
inline HeightMap smooth_map(int w, int h, double amp = 40.0) {
  HeightMap m;
  m.width = w;
  m.height = h;
  m.metres = true;
  m.source = "smooth_map";
  m.texels.resize(size_t(w) * size_t(h));
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i)
      m.texels[size_t(j) * size_t(w) + size_t(i)] =
          float(amp * (1.0 + 0.6 * std::sin(0.21 * i + 0.4) * std::cos(0.17 * j) + 0.4 * std::sin(0.05 * (i + 2 * j))));
  return m;
}

/// @brief Flat ground on the left, a steep ramp (rise `rise` per texel) on the right half.
inline HeightMap cliff_map(int w, int h, double rise) {
  HeightMap m;
  m.width = w;
  m.height = h;
  m.metres = true;
  m.source = "cliff_map";
  m.texels.resize(size_t(w) * size_t(h));
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) m.texels[size_t(j) * size_t(w) + size_t(i)] = float(i < w / 2 ? 0.0 : (i - w / 2) * rise);
  return m;
}

}  // namespace wg::model::testing
