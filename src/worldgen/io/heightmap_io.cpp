#include <worldgen/io/heightmap_io.h>

#include <algorithm>
#include <cmath>

#include <OpenImageIO/imageio.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <worldgen/core/atomic_file.h>
#include <worldgen/core/error.h>
#include <worldgen/core/message.h>
#include <worldgen/core/math.h>

namespace wg::io {

namespace fs = std::filesystem;

namespace {

std::string lower_ext(const fs::path& p) {
  auto e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

bool is_image_ext(const std::string& e) { return e == ".png" || e == ".exr" || e == ".jpg" || e == ".jpeg" || e == ".hdr"; }

// Height maps beyond this many samples, texels × channels (a 16384 × 16384 one-channel DEM
// tile, 1 GiB of floats), are refused before they are read: a header that claims more is
// corrupt or more than a scene can use (docs/decisions.md 55).
constexpr uint64_t kMaxTexels = uint64_t(1) << 28;

void check_size(const fs::path& path, int64_t width, int64_t height, int64_t channels) {
  if (width <= 0 || height <= 0 || channels <= 0)
    throw InputError(fmt::format("{}: the image claims {} × {} texels × {} channels", path.string(), width, height, channels));
  // the decoder holds the whole image, every channel, in its own format (up to 8 bytes a sample)
  if (uint64_t(width) * uint64_t(height) * uint64_t(channels) > kMaxTexels || channels > 64)
    throw InputError(fmt::format("{}: {} × {} texels × {} channels is too large or corrupt: at most {} samples are read", path.string(),
                                 width, height, channels, kMaxTexels));
}

// OpenImageIO decodes a scanline image in chunks of at least 256 rows (its "read_chunk"), a
// tiled one a row of tiles at a time, every channel in the file's own formats, whatever the
// caller asks for: a very wide image makes that chunk large however few texels it has (a
// 16.7 M × 2 EXR asked for 16 GiB). The chunk is bounded before anything is read.
constexpr uint64_t kMaxDecodeChunk = uint64_t(1) << 30;

void check_decode_chunk(const fs::path& path, const OIIO::ImageSpec& spec) {
  const bool tiled = spec.tile_width > 0 && spec.tile_height > 0;
  const uint64_t rows = tiled ? uint64_t(spec.tile_height) * uint64_t(std::max(spec.tile_depth, 1)) : 256;
  const uint64_t tw = tiled ? uint64_t(spec.tile_width) : 1;
  const uint64_t width = (uint64_t(spec.width) + tw - 1) / tw * tw;  // whole tiles
  const uint64_t bytes = rows * width * uint64_t(spec.pixel_bytes(true));
  if (bytes > kMaxDecodeChunk)
    throw InputError(fmt::format("{}: decoding {} × {} texels × {} channel{}{} would take {} MiB at a time: at most {} MiB, the "
                                 "file is corrupt or too wide",
                                 path.string(), spec.width, spec.height, spec.nchannels, spec.nchannels == 1 ? "" : "s",
                                 tiled ? fmt::format(" in {} × {} tiles", spec.tile_width, spec.tile_height) : std::string(),
                                 bytes >> 20, kMaxDecodeChunk >> 20));
}

struct GdalCloser {
  void operator()(GDALDataset* d) const { GDALClose(d); }
};

model::HeightMap read_with_oiio(const fs::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) throw InputError(fmt::format("{}: cannot read image: {}", path.string(), quote(OIIO::geterror())));
  const OIIO::ImageSpec& spec = in->spec();
  check_size(path, spec.width, spec.height, spec.nchannels);
  check_decode_chunk(path, spec);
  model::HeightMap m;
  m.width = spec.width;
  m.height = spec.height;
  m.source = path.string();
  const auto bt = spec.format.basetype;
  m.metres = bt == OIIO::TypeDesc::FLOAT || bt == OIIO::TypeDesc::HALF || bt == OIIO::TypeDesc::DOUBLE;
  // the first channel as float; OIIO normalises integer formats to [0, 1]
  m.texels.resize(size_t(spec.width) * size_t(spec.height));
  if (!in->read_image(0, 0, 0, 1, OIIO::TypeDesc::FLOAT, m.texels.data()))
    throw InputError(fmt::format("{}: cannot decode image: {}", path.string(), quote(in->geterror())));
  return m;
}

model::HeightMap read_with_gdal(const fs::path& path, GDALDataset* ds) {
  model::HeightMap m;
  m.width = ds->GetRasterXSize();
  m.height = ds->GetRasterYSize();
  check_size(path, m.width, m.height, 1);
  m.source = path.string();
  m.metres = true;
  GDALRasterBand* band = ds->GetRasterBand(1);
  if (!band) throw InputError(fmt::format("{}: the raster has no band", path.string()));
  m.texels.resize(size_t(m.width) * size_t(m.height));
  if (band->RasterIO(GF_Read, 0, 0, m.width, m.height, m.texels.data(), m.width, m.height, GDT_Float32, 0, 0) != CE_None)
    throw InputError(fmt::format("{}: cannot read the elevation band", path.string()));
  // no-data texels take the lowest valid elevation
  int has_nodata = 0;
  const double nodata = band->GetNoDataValue(&has_nodata);
  float lowest = INFINITY;
  for (float v : m.texels)
    if (std::isfinite(v) && !(has_nodata && double(v) == nodata)) lowest = std::min(lowest, v);
  if (!std::isfinite(lowest)) throw InputError(fmt::format("{}: every texel is no-data", path.string()));
  for (float& v : m.texels)
    if (!std::isfinite(v) || (has_nodata && double(v) == nodata)) v = lowest;
  // texel size in metres from the geotransform (geographic CRS: metres at the centre latitude)
  double gt[6];
  if (ds->GetGeoTransform(gt) == CE_None) {
    double sx = std::hypot(gt[1], gt[4]), sz = std::hypot(gt[2], gt[5]);
    const OGRSpatialReference* srs = ds->GetSpatialRef();
    if (srs && srs->IsGeographic()) {
      constexpr double kEarthRadius = 6371008.8;  // mean radius, m
      const double lat = gt[3] + 0.5 * m.width * gt[4] + 0.5 * m.height * gt[5];
      const double metre_per_deg = kEarthRadius * wg::kPi / 180.0;
      sx *= metre_per_deg * std::cos(wg::radians(lat));
      sz *= metre_per_deg;
    } else if (srs && srs->IsProjected()) {
      const double unit = srs->GetLinearUnits();
      sx *= unit;
      sz *= unit;
    }
    m.texel_size_x = sx;
    m.texel_size_z = sz;
  }
  return m;
}

}  // namespace

namespace {
void register_gdal() {
  static const bool registered = [] {
    GDALAllRegister();
    CPLSetErrorHandler(CPLQuietErrorHandler);
    return true;
  }();
  (void)registered;
}
}  // namespace

namespace {

model::HeightMap read_heightmap_unguarded(const fs::path& path) {
  if (!fs::exists(path)) throw InputError(fmt::format("{}: no such file", path.string()));
  const std::string ext = lower_ext(path);
  if (is_image_ext(ext)) return read_with_oiio(path);
  register_gdal();
  std::unique_ptr<GDALDataset, GdalCloser> ds(GDALDataset::Open(path.string().c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  if (!ds) throw InputError(fmt::format("{}: not a raster GDAL can read: {}", path.string(), quote(CPLGetLastErrorMsg())));
  double gt[6];
  const bool georef = ds->GetGeoTransform(gt) == CE_None || ds->GetSpatialRef() != nullptr;
  if ((ext == ".tif" || ext == ".tiff") && !georef) {
    ds.reset();
    return read_with_oiio(path);  // a plain image: integer data normalised to [0, 1]
  }
  return read_with_gdal(path, ds.get());
}

}  // namespace

model::HeightMap read_heightmap(const fs::path& path) {
  try {
    return read_heightmap_unguarded(path);
  } catch (const std::bad_alloc&) {
    throw InputError(fmt::format("{}: too large or corrupt (out of memory while reading it)", path.string()));
  }
}

std::optional<Georeference> read_georeference(const fs::path& path) {
  if (is_image_ext(lower_ext(path))) return std::nullopt;
  register_gdal();
  std::unique_ptr<GDALDataset, GdalCloser> ds(GDALDataset::Open(path.string().c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  if (!ds) return std::nullopt;
  Georeference g;
  if (ds->GetGeoTransform(g.transform.data()) != CE_None) return std::nullopt;
  if (const char* wkt = ds->GetProjectionRef()) g.wkt = wkt;
  g.width = ds->GetRasterXSize();
  g.height = ds->GetRasterYSize();
  return g;
}

void write_geotiff(const fs::path& path, const std::vector<float>& values, int width, int height, const Georeference& geo,
                   const std::string& description, int bits) {
  register_gdal();
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (!driver) throw std::runtime_error("GDAL has no GTiff driver");
  AtomicFile file(path);
  {
    char** options = nullptr;
    options = CSLSetNameValue(options, "COMPRESS", "DEFLATE");
    const GDALDataType type = bits == 16 ? GDT_UInt16 : GDT_Float32;
    std::unique_ptr<GDALDataset, GdalCloser> ds(driver->Create(file.temp_path().string().c_str(), width, height, 1, type, options));
    CSLDestroy(options);
    if (!ds) throw std::runtime_error(fmt::format("{}: cannot write: {}", path.string(), CPLGetLastErrorMsg()));
    std::array<double, 6> t = geo.transform;
    ds->SetGeoTransform(t.data());
    if (!geo.wkt.empty()) ds->SetProjection(geo.wkt.c_str());
    ds->SetMetadataItem("TIFFTAG_IMAGEDESCRIPTION", description.c_str());
    GDALRasterBand* band = ds->GetRasterBand(1);
    CPLErr err;
    if (bits == 16) {
      const auto [lo_it, hi_it] = std::minmax_element(values.begin(), values.end());
      const double lo = *lo_it, span = *hi_it > *lo_it ? double(*hi_it) - lo : 1.0;
      std::vector<uint16_t> px(values.size());
      for (size_t n = 0; n < px.size(); ++n) px[n] = uint16_t(std::lround(65535.0 * (double(values[n]) - lo) / span));
      band->SetScale(span / 65535.0);
      band->SetOffset(lo);
      err = band->RasterIO(GF_Write, 0, 0, width, height, px.data(), width, height, GDT_UInt16, 0, 0);
    } else {
      std::vector<float> copy = values;
      err = band->RasterIO(GF_Write, 0, 0, width, height, copy.data(), width, height, GDT_Float32, 0, 0);
    }
    if (err != CE_None) throw std::runtime_error(fmt::format("{}: cannot write: {}", path.string(), CPLGetLastErrorMsg()));
  }
  file.commit();
}

void write_heightmap(const fs::path& path, const std::vector<float>& heights, int nx, int nz, const std::string& quantity,
                     const std::string& unit, int bits) {
  const std::string ext = lower_ext(path);
  if (ext != ".png" && ext != ".exr" && ext != ".tif" && ext != ".tiff")
    throw InputError(fmt::format("{}: height maps are written as .png (16-bit), .exr or .tif (float)", path.string()));
  AtomicFile file(path);
  auto out = OIIO::ImageOutput::create(path.string());
  if (!out) throw std::runtime_error(fmt::format("{}: no image writer: {}", path.string(), OIIO::geterror()));
  const auto [lo_it, hi_it] = std::minmax_element(heights.begin(), heights.end());
  const float lo = *lo_it, hi = *hi_it;
  bool ok = true;
  if (ext == ".png" || bits == 16) {
    OIIO::ImageSpec spec(nx, nz, 1, OIIO::TypeDesc::UINT16);
    spec.attribute("worldgen:" + quantity + "_min", lo);
    spec.attribute("worldgen:" + quantity + "_max", hi);
    spec.attribute("Description", fmt::format("worldgen {} map: 0 = {} {}, 65535 = {} {}", quantity, lo, unit, hi, unit));
    std::vector<uint16_t> px(heights.size());
    const float span = hi > lo ? hi - lo : 1.0f;
    for (size_t n = 0; n < px.size(); ++n) px[n] = uint16_t(std::lround(65535.0f * (heights[n] - lo) / span));
    ok = out->open(file.temp_path().string(), spec) && out->write_image(OIIO::TypeDesc::UINT16, px.data());
  } else {
    OIIO::ImageSpec spec(nx, nz, 1, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"Y"};
    spec.attribute("worldgen:units", unit);
    ok = out->open(file.temp_path().string(), spec) && out->write_image(OIIO::TypeDesc::FLOAT, heights.data());
  }
  ok = out->close() && ok;
  if (!ok) throw std::runtime_error(fmt::format("{}: cannot write: {}", path.string(), out->geterror()));
  file.commit();
}

}  // namespace wg::io
