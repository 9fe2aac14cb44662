#include <worldgen/io/image_io.h>

#include <algorithm>
#include <cmath>

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <worldgen/core/atomic_file.h>
#include <worldgen/core/error.h>

namespace wg::io {

float linear_to_srgb(float v) {
  v = std::clamp(v, 0.0f, 1.0f);
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

void write_image(const std::filesystem::path& path, int width, int height, int channels, const std::vector<float>& px,
                 const ImageMetadata& meta) {
  const auto ext = path.extension().string();
  if (ext != ".exr" && ext != ".png") throw InputError(fmt::format("{}: images are written as .png or .exr", path.string()));
  AtomicFile file(path);
  auto out = OIIO::ImageOutput::create(path.string());
  if (!out) throw std::runtime_error(fmt::format("{}: no image writer: {}", path.string(), OIIO::geterror()));
  bool ok;
  if (ext == ".exr") {
    OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::FLOAT);
    if (channels == 1) spec.channelnames = {"Y"};
    spec.attribute("compression", "zip");
    if (!meta.datetime.empty()) spec.attribute("DateTime", meta.datetime);
    for (const auto& [k, v] : meta.strings) spec.attribute(k, v);
    ok = out->open(file.temp_path().string(), spec) && out->write_image(OIIO::TypeDesc::FLOAT, px.data());
  } else {
    OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:ColorSpace", "sRGB");
    for (const auto& [k, v] : meta.strings) spec.attribute(k, v);
    std::vector<uint8_t> bytes(px.size());
    for (size_t i = 0; i < px.size(); ++i) bytes[i] = uint8_t(std::lround(255.0f * linear_to_srgb(px[i])));
    ok = out->open(file.temp_path().string(), spec) && out->write_image(OIIO::TypeDesc::UINT8, bytes.data());
  }
  ok = out->close() && ok;
  if (!ok) throw std::runtime_error(fmt::format("{}: cannot write: {}", path.string(), out->geterror()));
  file.commit();
}

}  // namespace wg::io
