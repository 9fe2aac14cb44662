// SPEC.md §3: terrain from a height map with steepness-weighted hybrid multifractal detail.
#include <worldgen/model/terrain.h>

#include <algorithm>
#include <cmath>

#include <worldgen/core/param_error.h>

namespace wg::model {

float HeightMap::min_value() const { return texels.empty() ? 0.0f : *std::min_element(texels.begin(), texels.end()); }
float HeightMap::max_value() const { return texels.empty() ? 0.0f : *std::max_element(texels.begin(), texels.end()); }

void TerrainParams::validate() const {
  if (box.empty()) throw ParamError("max", "must exceed min on every axis");
  require_range("height_scale", height_scale, 0.0, 1e5);
  require_range("detail.gradient_weight", gradient_weight, 0.0, 10.0);
  require_range("detail.amplitude", amplitude, 0.0, 1e4);
  require_range("surface_depth", surface_depth, 0.0, 1e4);
  try {
    detail.validate();
  } catch (const ParamError& e) {
    throw ParamError("detail." + e.field(), e.message());
  }
  for (size_t i = 0; i < rules.size(); ++i) {
    const auto& r = rules[i];
    if (!(r.slope_min >= 0 && r.slope_min <= r.slope_max && r.slope_max <= 90))
      throw ParamError(fmt::format("rule[{}].slope", i), "must be [lo, hi] with 0 <= lo <= hi <= 90 degrees");
    if (!(r.altitude_min <= r.altitude_max))
      throw ParamError(fmt::format("rule[{}].altitude", i), "must be [lo, hi] with lo <= hi");
  }
}

namespace {
constexpr int kMeanTableSize = 33;
constexpr double kLatticePerTexel = 2.0;

// R2 low-discrepancy sequence (Roberts 2018): deterministic, evenly spread sample points.
void r2_point(int n, double& u, double& v) {
  constexpr double g = 1.32471795724474602596;
  u = std::fmod(0.5 + n / g, 1.0);
  v = std::fmod(0.5 + n / (g * g), 1.0);
}
}  // namespace

namespace {
const TerrainParams& validated(const TerrainParams& p) {
  p.validate();
  return p;
}
}  // namespace

Terrain::Terrain(const HeightMap& map, const TerrainParams& params)
    : m_params(validated(params)), m_w(map.width), m_h(map.height), m_fractal(params.detail, params.seed) {
  if (m_w < 2 || m_h < 2 || map.texels.size() != size_t(m_w) * size_t(m_h))
    throw InputError(fmt::format("{}: height map must be at least 2 × 2 texels, got {} × {}", map.source, m_w, m_h));
  const Box3d& box = params.box;
  m_sx = box.extent().x / m_w;
  m_sz = box.extent().z / m_h;

  // texel values to world heights
  const double datum = params.datum.value_or(map.metres ? double(map.min_value()) : 0.0);
  m_heights.resize(map.texels.size());
  for (size_t n = 0; n < m_heights.size(); ++n) {
    if (!std::isfinite(map.texels[n]))
      throw InputError(fmt::format("{}: texel {} is not a finite number", map.source, n));
    m_heights[n] = box.lo.y + params.height_scale * (double(map.texels[n]) - datum);
  }

  // steepness g = 1 − |N_y|/|N| and slope from central differences (one-sided at the border)
  m_g.resize(m_heights.size());
  m_slope.resize(m_heights.size());
  for (int j = 0; j < m_h; ++j)
    for (int i = 0; i < m_w; ++i) {
      const int i0 = std::max(i - 1, 0), i1 = std::min(i + 1, m_w - 1);
      const int j0 = std::max(j - 1, 0), j1 = std::min(j + 1, m_h - 1);
      const double dx = m_heights[idx(i1, j)] - m_heights[idx(i0, j)];
      const double dy = m_heights[idx(i, j1)] - m_heights[idx(i, j0)];
      const double ax = (i1 - i0) * m_sx, az = (j1 - j0) * m_sz;
      const Vec3d du(ax, dx, 0.0), dv(0.0, dy, az);
      const Vec3d nrm = cross(du, dv);  // = (2·Dx, −4, 2·Dy) for unit spacing
      const double cos_t = std::fabs(nrm.y) / length(nrm);
      m_g[idx(i, j)] = float((1.0 - cos_t) * params.gradient_weight);
      m_slope[idx(i, j)] = float(degrees(std::acos(std::clamp(cos_t, 0.0, 1.0))));
    }

  // centring table E[detail | g] and σ₀, over a fixed low-discrepancy point set
  m_gmax = params.gradient_weight;
  m_mean_table.resize(kMeanTableSize);
  constexpr int kSamples = 4096;
  constexpr double kDomain = 64.0;  // texel units
  for (int t = 0; t < kMeanTableSize; ++t) {
    const float g = float(m_gmax * t / (kMeanTableSize - 1));
    double sum = 0, sum2 = 0;
    for (int n = 0; n < kSamples; ++n) {
      double u, v;
      r2_point(n, u, v);
      const double d = m_fractal.eval2(float(u * kDomain), float(v * kDomain), g);
      sum += d;
      sum2 += d * d;
    }
    m_mean_table[size_t(t)] = sum / kSamples;
    if (t == 0) {
      const double var = sum2 / kSamples - (sum / kSamples) * (sum / kSamples);
      m_sigma0 = var > 1e-12 ? std::sqrt(var) : 1.0;
    }
  }

  // guaranteed detail range (centred, normalised, × amplitude)
  const auto b = noise::fractal_bound(params.detail, m_fractal.weights(), {0.0, m_gmax}, noise::kNoiseBound);
  const auto [emin, emax] = std::minmax_element(m_mean_table.begin(), m_mean_table.end());
  m_detail_lo = params.amplitude * (b.lo - *emax) / m_sigma0;
  m_detail_hi = params.amplitude * (b.hi - *emin) / m_sigma0;
  const auto [hmin, hmax] = std::minmax_element(m_heights.begin(), m_heights.end());
  m_bound_lo = *hmin + m_detail_lo;
  m_bound_hi = *hmax + m_detail_hi;

  // tile min/max of texel heights
  m_tw = (m_w + kTile - 1) / kTile;
  m_th = (m_h + kTile - 1) / kTile;
  m_tile_lo.assign(size_t(m_tw) * size_t(m_th), 1e300);
  m_tile_hi.assign(size_t(m_tw) * size_t(m_th), -1e300);
  for (int j = 0; j < m_h; ++j)
    for (int i = 0; i < m_w; ++i) {
      const size_t t = size_t(j / kTile) * size_t(m_tw) + size_t(i / kTile);
      m_tile_lo[t] = std::min(m_tile_lo[t], m_heights[idx(i, j)]);
      m_tile_hi[t] = std::max(m_tile_hi[t], m_heights[idx(i, j)]);
    }
}

template <typename F>
double Terrain::bilinear(const std::vector<F>& v, double x, double z) const {
  const double u = std::clamp((x - m_params.box.lo.x) / m_sx - 0.5, 0.0, double(m_w - 1));
  const double w = std::clamp((z - m_params.box.lo.z) / m_sz - 0.5, 0.0, double(m_h - 1));
  const int i = std::min(int(u), m_w - 2), j = std::min(int(w), m_h - 2);
  const double tu = u - i, tw = w - j;
  const double a = lerp(tu, double(v[idx(i, j)]), double(v[idx(i + 1, j)]));
  const double b = lerp(tu, double(v[idx(i, j + 1)]), double(v[idx(i + 1, j + 1)]));
  return lerp(tw, a, b);
}

double Terrain::map_height(double x, double z) const { return bilinear(m_heights, x, z); }
double Terrain::steepness(double x, double z) const { return bilinear(m_g, x, z); }
double Terrain::slope_degrees(double x, double z) const { return bilinear(m_slope, x, z); }

double Terrain::detail_mean(double g) const {
  if (m_gmax <= 0) return m_mean_table[0];
  const double t = std::clamp(g / m_gmax, 0.0, 1.0) * (kMeanTableSize - 1);
  const int k = std::min(int(t), kMeanTableSize - 2);
  return lerp(t - k, m_mean_table[size_t(k)], m_mean_table[size_t(k) + 1]);
}

void Terrain::detail_coords(double x, double z, float& u, float& v) const {
  // the first octave's dominant wavelength is one texel: Perlin noise oscillates over about
  // two lattice cells, so the lattice is half a texel (docs/decisions.md)
  u = float(kLatticePerTexel * (x - m_params.box.lo.x) / m_sx);
  v = float(kLatticePerTexel * (z - m_params.box.lo.z) / m_sz);
}

double Terrain::detail(double x, double z) const {
  const double g = steepness(x, z);
  float u, v;
  detail_coords(x, z, u, v);
  return (double(m_fractal.eval2(u, v, float(g))) - detail_mean(g)) / m_sigma0;
}

double Terrain::height(double x, double z) const {
  const double h = map_height(x, z);
  return m_params.amplitude > 0 ? h + m_params.amplitude * detail(x, z) : h;
}

const MaterialRule& Terrain::rule_at(double altitude, double slope_deg) const {
  for (const auto& r : m_params.rules)
    if (r.matches(altitude, slope_deg)) return r;
  return m_params.fallback;
}

void Terrain::range_over(const Box3d& box, double& lo, double& hi) const {
  // texels whose bilinear influence reaches the box's x–z rectangle
  const auto to_i = [&](double x) { return int(std::floor((x - m_params.box.lo.x) / m_sx - 0.5)); };
  const auto to_j = [&](double z) { return int(std::floor((z - m_params.box.lo.z) / m_sz - 0.5)); };
  const int i0 = std::clamp(to_i(box.lo.x), 0, m_w - 1), i1 = std::clamp(to_i(box.hi.x) + 1, 0, m_w - 1);
  const int j0 = std::clamp(to_j(box.lo.z), 0, m_h - 1), j1 = std::clamp(to_j(box.hi.z) + 1, 0, m_h - 1);
  lo = 1e300;
  hi = -1e300;
  for (int tj = j0 / kTile; tj <= j1 / kTile; ++tj)
    for (int ti = i0 / kTile; ti <= i1 / kTile; ++ti) {
      const size_t t = size_t(tj) * size_t(m_tw) + size_t(ti);
      lo = std::min(lo, m_tile_lo[t]);
      hi = std::max(hi, m_tile_hi[t]);
    }
  lo += m_detail_lo;
  hi += m_detail_hi;
}

BlockClass Terrain::classify(const Box3d& box, VoxelSample& uniform) const {
  double lo, hi;
  range_over(box, lo, hi);
  const double water = m_params.water_level.value_or(-1e300);
  if (box.lo.y >= hi && box.lo.y >= water) return BlockClass::Empty;
  if (box.hi.y + m_params.surface_depth < lo) {
    uniform = {1.0f, int32_t(m_params.bedrock_type), m_params.bedrock_material};
    return BlockClass::Uniform;
  }
  return BlockClass::Mixed;
}

void Terrain::column_heights(const Block& block, double* H) const {
  const double v = block.voxel;
  // the surface of the block's 64 columns, the detail in one batched call
  constexpr int kCols = kBlockDim * kBlockDim;
  for (int c = 0; c < kCols; ++c) H[c] = map_height(block.first.x + (c / kBlockDim) * v, block.first.z + (c % kBlockDim) * v);
  if (m_params.amplitude > 0) {
    float u[kCols], w[kCols], g[kCols], d[kCols];
    for (int c = 0; c < kCols; ++c) {
      const double x = block.first.x + (c / kBlockDim) * v, z = block.first.z + (c % kBlockDim) * v;
      detail_coords(x, z, u[c], w[c]);
      g[c] = float(steepness(x, z));
    }
    m_fractal.eval2(u, w, g, d, kCols);
    for (int c = 0; c < kCols; ++c) H[c] += m_params.amplitude * (double(d[c]) - detail_mean(g[c])) / m_sigma0;
  }
}

BlockClass Terrain::classify_block(const Block& block, const Vec3i& count, VoxelSample& uniform) const {
  const Box3d b = block.bounds();
  const Box3d box{b.lo, b.lo + Vec3d(count) * block.voxel};
  const BlockClass bound = classify(box, uniform);
  if (bound != BlockClass::Mixed) return bound;
  // undecided by the bounds: the exact surface at the voxels' columns decides
  double H[kBlockDim * kBlockDim];
  column_heights(block, H);
  double lo = 1e300, hi = -1e300;
  for (int i = 0; i < count.x; ++i)
    for (int k = 0; k < count.z; ++k) {
      lo = std::min(lo, H[i * kBlockDim + k]);
      hi = std::max(hi, H[i * kBlockDim + k]);
    }
  const double v = block.voxel;
  const double bottom = block.first.y - 0.5 * v, top_centre = block.first.y + (count.y - 1) * v;
  const double water = m_params.water_level.value_or(-1e300);
  if (bottom >= hi && bottom >= water) return BlockClass::Empty;  // no voxel holds ground or water
  if (top_centre + 0.5 * v <= lo && lo - top_centre > m_params.surface_depth) {
    uniform = {1.0f, int32_t(m_params.bedrock_type), m_params.bedrock_material};  // every voxel full and deep
    return BlockClass::Uniform;
  }
  return BlockClass::Mixed;
}

void Terrain::sample_block(const Block& block, VoxelSample* out) const {
  const double v = block.voxel;
  const bool has_water = m_params.water_level.has_value();
  const double water = m_params.water_level.value_or(0.0);
  double H[kBlockDim * kBlockDim];
  column_heights(block, H);
  for (int i = 0; i < kBlockDim; ++i)
    for (int k = 0; k < kBlockDim; ++k) {
      const double x = block.first.x + i * v, z = block.first.z + k * v;
      const double h = H[i * kBlockDim + k];
      const MaterialRule& rule = rule_at(h, slope_degrees(x, z));
      for (int j = 0; j < kBlockDim; ++j) {
        const double yc = block.first.y + j * v, bottom = yc - 0.5 * v;
        VoxelSample& s = out[block_index(i, j, k)];
        // fractional coverage of the voxel by the ground: its iso-surface 0.5 lies at y = H
        const double cover = std::clamp((h - bottom) / v, 0.0, 1.0);
        if (cover > 0.0) {
          const bool deep = h - yc > m_params.surface_depth;
          s = deep ? VoxelSample{float(cover), int32_t(m_params.bedrock_type), m_params.bedrock_material}
                   : VoxelSample{float(cover), int32_t(rule.type), rule.material};
        } else if (has_water && bottom < water) {
          s = {float(std::clamp((water - bottom) / v, 0.0, 1.0)), int32_t(ElementType::Water), m_params.water_material};
        } else {
          s = {};
        }
      }
    }
}

TriangleMesh Terrain::mesh(double spacing) const {
  const Box3d& b = m_params.box;
  const int nx = std::max(2, int(std::ceil(b.extent().x / spacing)) + 1);
  const int nz = std::max(2, int(std::ceil(b.extent().z / spacing)) + 1);
  const double dx = b.extent().x / (nx - 1), dz = b.extent().z / (nz - 1);
  TriangleMesh m;
  m.positions.resize(size_t(nx) * size_t(nz));
  m.normals.resize(m.positions.size());
  for (int j = 0; j < nz; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = b.lo.x + i * dx, z = b.lo.z + j * dz;
      m.positions[size_t(j) * size_t(nx) + size_t(i)] = Vec3f(Vec3d(x, height(x, z), z));
    }
  for (int j = 0; j < nz; ++j)
    for (int i = 0; i < nx; ++i) {
      const auto at = [&](int a, int c) { return Vec3d(m.positions[size_t(c) * size_t(nx) + size_t(a)]); };
      const int i0 = std::max(i - 1, 0), i1 = std::min(i + 1, nx - 1);
      const int j0 = std::max(j - 1, 0), j1 = std::min(j + 1, nz - 1);
      const Vec3d du = at(i1, j) - at(i0, j), dv = at(i, j1) - at(i, j0);
      m.normals[size_t(j) * size_t(nx) + size_t(i)] = Vec3f(normalize(cross(dv, du)));
    }
  m.indices.reserve(size_t(nx - 1) * size_t(nz - 1) * 6);
  for (int j = 0; j + 1 < nz; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const auto a = uint32_t(j * nx + i), bq = a + 1, c = a + uint32_t(nx), d = c + 1;
      // counter-clockwise seen from +y (x right, z toward the viewer's bottom)
      m.indices.insert(m.indices.end(), {a, c, bq, bq, c, d});
    }
  return m;
}

std::vector<float> Terrain::sample_heights(int nx, int nz) const {
  const Box3d& b = m_params.box;
  std::vector<float> out(size_t(nx) * size_t(nz));
  for (int j = 0; j < nz; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = b.lo.x + (i + 0.5) * b.extent().x / nx, z = b.lo.z + (j + 0.5) * b.extent().z / nz;
      out[size_t(j) * size_t(nx) + size_t(i)] = float(height(x, z));
    }
  return out;
}

}  // namespace wg::model
