// Height maps through our OpenImageIO and GDAL wrappers: the first byte picks the format the
// file is named as (PNG, GeoTIFF, EXR, an ASCII grid), the rest is the file.
#include "fuzz_common.h"

#include <worldgen/io/heightmap_io.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* const kExt[] = {".png", ".tif", ".exr", ".asc"};
  const auto path = wg::fuzz::input_file(wg::fuzz::bytes(data + 1, size - 1), kExt[data[0] % 4]);
  try {
    wg::io::read_heightmap(path);
  } catch (const wg::InputError& e) {
    wg::fuzz::check_refusal(e, path.string());
  }
  return 0;
}
