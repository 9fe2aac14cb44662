// Images out (OpenImageIO), atomically: linear EXR (float) or display PNG (sRGB, 8-bit) by
// the extension.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace wg::io {

struct ImageMetadata {
  /// EXR's capture date ("YYYY:MM:DD HH:MM:SS"); empty: OpenImageIO stamps the current time
  std::string datetime;
  std::map<std::string, std::string> strings;  ///< more string attributes
};

/// @brief Writes width × height pixels of `channels` floats (row 0 at the top). `.exr`: linear
/// 32-bit float; `.png`: sRGB-encoded 8-bit, clamped to [0, 1]. Throws InputError on another
/// extension, std::runtime_error when the write fails (nothing is left behind).
void write_image(const std::filesystem::path& path, int width, int height, int channels, const std::vector<float>& pixels,
                 const ImageMetadata& meta = {});

/// @brief The sRGB transfer function (IEC 61966-2-1) of a linear value in [0, 1].
float linear_to_srgb(float v);

}  // namespace wg::io
