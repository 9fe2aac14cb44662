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

  // per tile of texels: the range of texel heights, the steepest step to the next texel
  // along x and z (the bilinear map's slope between them), and the detail's guaranteed range
  // for the tile's range of g (bilinear, g between texels stays within it)
  m_tw = (m_w + kTile - 1) / kTile;
  m_th = (m_h + kTile - 1) / kTile;
  const size_t tiles = size_t(m_tw) * size_t(m_th);
  m_tiles.assign(tiles, TileRange{1e300, -1e300, 0.0, 0.0, m_detail_lo, m_detail_hi});
  std::vector<float> g_lo(tiles, 1e30f), g_hi(tiles, -1e30f);
  for (int j = 0; j < m_h; ++j)
    for (int i = 0; i < m_w; ++i) {
      const size_t t = size_t(j / kTile) * size_t(m_tw) + size_t(i / kTile);
      TileRange& r = m_tiles[t];
      const double h = m_heights[idx(i, j)];
      r.lo = std::min(r.lo, h);
      r.hi = std::max(r.hi, h);
      if (i + 1 < m_w) r.dx = std::max(r.dx, std::fabs(m_heights[idx(i + 1, j)] - h) / m_sx);
      if (j + 1 < m_h) r.dz = std::max(r.dz, std::fabs(m_heights[idx(i, j + 1)] - h) / m_sz);
      g_lo[t] = std::min(g_lo[t], m_g[idx(i, j)]);
      g_hi[t] = std::max(g_hi[t], m_g[idx(i, j)]);
    }
  if (params.amplitude > 0)
    for (size_t t = 0; t < tiles; ++t) {
      const double gl = g_lo[t], gh = g_hi[t];
      const auto bt = noise::fractal_bound(params.detail, m_fractal.weights(), {gl, gh}, noise::kNoiseBound);
      // E[detail | g] is piecewise linear in g: its extremes over [gl, gh] lie at the ends or nodes
      double e_lo = std::min(detail_mean(gl), detail_mean(gh)), e_hi = std::max(detail_mean(gl), detail_mean(gh));
      for (int n = 0; n < kMeanTableSize; ++n) {
        const double gn = m_gmax * n / (kMeanTableSize - 1);
        if (gn > gl && gn < gh) {
          e_lo = std::min(e_lo, m_mean_table[size_t(n)]);
          e_hi = std::max(e_hi, m_mean_table[size_t(n)]);
        }
      }
      m_tiles[t].dlo = std::max(m_detail_lo, params.amplitude * (bt.lo - e_hi) / m_sigma0);
      m_tiles[t].dhi = std::min(m_detail_hi, params.amplitude * (bt.hi - e_lo) / m_sigma0);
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

Terrain::TileRange Terrain::range_over(const Box3d& box) const {
  // texels whose bilinear influence reaches the box's x–z rectangle
  const auto to_i = [&](double x) { return int(std::floor((x - m_params.box.lo.x) / m_sx - 0.5)); };
  const auto to_j = [&](double z) { return int(std::floor((z - m_params.box.lo.z) / m_sz - 0.5)); };
  const int i0 = std::clamp(to_i(box.lo.x), 0, m_w - 1), i1 = std::clamp(to_i(box.hi.x) + 1, 0, m_w - 1);
  const int j0 = std::clamp(to_j(box.lo.z), 0, m_h - 1), j1 = std::clamp(to_j(box.hi.z) + 1, 0, m_h - 1);
  TileRange r{1e300, -1e300, 0.0, 0.0, 1e300, -1e300};
  for (int tj = j0 / kTile; tj <= j1 / kTile; ++tj)
    for (int ti = i0 / kTile; ti <= i1 / kTile; ++ti) {
      const TileRange& t = m_tiles[size_t(tj) * size_t(m_tw) + size_t(ti)];
      r = {std::min(r.lo, t.lo),   std::max(r.hi, t.hi),   std::max(r.dx, t.dx),
           std::max(r.dz, t.dz),   std::min(r.dlo, t.dlo), std::max(r.dhi, t.dhi)};
    }
  return r;
}

namespace {
constexpr int kCols = kBlockDim * kBlockDim;  // a block's columns, x major
constexpr int kBorder = 4 * kBlockDim;        // the columns beside them: −x, +x, −z, +z sides
constexpr double kDensityEps = 1e-9;          // classification's margin against rounding, in density
// 0.5 + the signed distance to the tangent plane (positive below) over the ramp, unclamped
inline double ground_ramp(double h, double ramp, double y) { return 0.5 + (h - y) / ramp; }
}  // namespace

BlockClass Terrain::classify(const Box3d& box, VoxelSample& uniform) const {
  // the voxels are unknown: the box spans at least one on each axis, and the bounds grow with it
  const double voxel = min_component(box.extent());
  return classify_bounds(box, voxel, surface_bound(box, voxel), uniform);
}

Terrain::SurfaceBound Terrain::surface_bound(const Box3d& box, double voxel) const {
  // H over the columns and their neighbours one voxel out (the gradient's central differences)
  const Vec3d border(0.5 * voxel, 0.0, 0.5 * voxel);
  const TileRange r = range_over({box.lo - border, box.hi + border});
  SurfaceBound b{r.lo + r.dlo, r.hi + r.dhi};
  // along x, H changes over a distance s by at most the map's steepest texel step times s
  // plus the detail's range, and in any case by at most hi − lo: over one voxel (a column to
  // its neighbour) and over two (a central difference, so voxel·sqrt(1 + |∇H|²) ≤ voxel_norm,
  // which grows with the voxel)
  const double range = b.hi - b.lo, detail = r.dhi - r.dlo;
  b.step_x = std::min(voxel * r.dx + detail, range);
  b.step_z = std::min(voxel * r.dz + detail, range);
  const double across_x = std::min(2 * voxel * r.dx + detail, range), across_z = std::min(2 * voxel * r.dz + detail, range);
  b.voxel_norm = std::hypot(voxel, 0.5 * across_x, 0.5 * across_z);
  return b;
}

BlockClass Terrain::classify_bounds(const Box3d& box, double voxel, const SurfaceBound& b, VoxelSample& uniform) const {
  // the ramp reaches half its length beyond H; the voxel centres lie half a voxel inside the
  // box's faces
  const double reach = 0.5 * kRampVoxels * b.voxel_norm - 0.5 * voxel;
  const double margin = reach + 1e-9 * (1.0 + std::fabs(b.lo) + std::fabs(b.hi) + std::fabs(box.lo.y) + std::fabs(box.hi.y));
  const double water = m_params.water_level.value_or(-1e300);
  if (box.lo.y >= water && box.lo.y - b.hi >= margin) return BlockClass::Empty;
  if (b.lo - box.hi.y >= margin && box.hi.y + m_params.surface_depth < b.lo) {
    uniform = {1.0f, int32_t(m_params.bedrock_type), m_params.bedrock_material};
    return BlockClass::Uniform;
  }
  return BlockClass::Mixed;
}

template <int N>
void Terrain::heights_at(const double (&x)[N], const double (&z)[N], double (&H)[N]) const {
  static_assert(N % 16 == 0);
  for (int c = 0; c < N; ++c) H[c] = map_height(x[c], z[c]);
  if (m_params.amplitude > 0) {
    // one batched call of whole SIMD vectors (8 or 16 lanes): a column's detail never comes
    // from the scalar tail, so it does not depend on its place in the batch and neighbouring
    // blocks, which see it as an inner and as a border column, agree on it
    float u[N], w[N], g[N], d[N];
    for (int c = 0; c < N; ++c) {
      detail_coords(x[c], z[c], u[c], w[c]);
      g[c] = float(steepness(x[c], z[c]));
    }
    m_fractal.eval2(u, w, g, d, size_t(N));
    for (int c = 0; c < N; ++c) H[c] += m_params.amplitude * (double(d[c]) - detail_mean(g[c])) / m_sigma0;
  }
}

void Terrain::inner_columns(const Block& block, Columns& c) const {
  const double v = block.voxel;
  double x[kCols], z[kCols];
  for (int n = 0; n < kCols; ++n) {
    x[n] = block.first.x + (n / kBlockDim) * v;
    z[n] = block.first.z + (n % kBlockDim) * v;
  }
  heights_at(x, z, c.H);
  for (int j = 0; j < kBlockDim; ++j) c.y[j] = block.first.y + j * v;
}

void Terrain::exact_ramps(const Block& block, Columns& c) const {
  // H one voxel beyond each side, then ∇H of the final surface by central differences over
  // 2·voxel (the detail adds relief the map's slope does not see)
  const double v = block.voxel;
  double x[kBorder], z[kBorder], B[kBorder];
  const auto put = [&](int n, double xn, double zn) {
    x[n] = xn;
    z[n] = zn;
  };
  for (int m = 0; m < kBlockDim; ++m) {
    const double along_x = block.first.x + m * v, along_z = block.first.z + m * v;
    put(m, block.first.x - v, along_z);                              // −x side
    put(kBlockDim + m, block.first.x + kBlockDim * v, along_z);      // +x
    put(2 * kBlockDim + m, along_x, block.first.z - v);              // −z
    put(3 * kBlockDim + m, along_x, block.first.z + kBlockDim * v);  // +z
  }
  heights_at(x, z, B);
  const auto at = [&](int i, int k) {
    if (i < 0) return B[k];
    if (i >= kBlockDim) return B[kBlockDim + k];
    if (k < 0) return B[2 * kBlockDim + i];
    if (k >= kBlockDim) return B[3 * kBlockDim + i];
    return c.H[i * kBlockDim + k];
  };
  for (int i = 0; i < kBlockDim; ++i)
    for (int k = 0; k < kBlockDim; ++k) {
      const double gx = (at(i + 1, k) - at(i - 1, k)) / (2.0 * v), gz = (at(i, k + 1) - at(i, k - 1)) / (2.0 * v);
      c.ramp[i * kBlockDim + k] = kRampVoxels * v * std::sqrt(1.0 + gx * gx + gz * gz);
    }
}

BlockClass Terrain::decide(const Columns& c, const Vec3i& count, double voxel, VoxelSample& uniform) const {
  // the density falls with y: each column's lowest and highest voxel stand for the others,
  // and a longer ramp than the true one only draws the density toward 0.5
  const double low = c.y[0], top = c.y[count.y - 1];
  bool empty = !m_params.water_level || low - 0.5 * voxel >= *m_params.water_level;  // no water
  bool full = true;
  for (int i = 0; i < count.x; ++i)
    for (int k = 0; k < count.z; ++k) {
      const int n = i * kBlockDim + k;
      empty = empty && ground_ramp(c.H[n], c.ramp[n], low) <= -kDensityEps;
      full = full && ground_ramp(c.H[n], c.ramp[n], top) >= 1.0 + kDensityEps && c.H[n] - top > m_params.surface_depth;
    }
  if (empty) return BlockClass::Empty;
  if (full) {
    uniform = {1.0f, int32_t(m_params.bedrock_type), m_params.bedrock_material};  // every voxel full and deep
    return BlockClass::Uniform;
  }
  return BlockClass::Mixed;
}

BlockClass Terrain::classify_block(const Block& block, const Vec3i& count, VoxelSample& uniform) const {
  const double v = block.voxel;
  const Box3d b = block.bounds();
  const Box3d box{b.lo, b.lo + Vec3d(count) * v};
  const SurfaceBound bound = surface_bound(box, v);
  if (const BlockClass cls = classify_bounds(box, v, bound, uniform); cls != BlockClass::Mixed) return cls;
  // undecided by the bounds: the exact surface at the voxels' columns, first with the
  // border columns only bounded (most blocks are decided there), then exact; Mixed is always
  // safe, Empty and Uniform are promises
  Columns c;
  inner_columns(block, c);
  // the surface passes through a voxel: its density is 0.5 ± ½·voxel/ramp, partial
  const double low = c.y[0] - 0.5 * v, top = c.y[count.y - 1] + 0.5 * v;
  for (int i = 0; i < count.x; ++i)
    for (int k = 0; k < count.z; ++k)
      if (const double h = c.H[i * kBlockDim + k]; h >= low && h <= top) return BlockClass::Mixed;
  const auto at = [&](int i, int k) { return c.H[i * kBlockDim + k]; };
  // |H(a) − H(b)| for a an inner column and b the border column two voxels away along x or z:
  // b lies in [lo, hi], and one voxel from the edge column between them
  const auto to_border = [&](double h, double edge, double step) {
    return std::min(std::max(std::fabs(h - bound.lo), std::fabs(h - bound.hi)), std::fabs(h - edge) + step);
  };
  constexpr int kLast = kBlockDim - 1;
  for (int i = 0; i < kBlockDim; ++i)
    for (int k = 0; k < kBlockDim; ++k) {
      const double dx = i == 0       ? to_border(at(1, k), at(0, k), bound.step_x)
                        : i == kLast ? to_border(at(kLast - 1, k), at(kLast, k), bound.step_x)
                                     : std::fabs(at(i + 1, k) - at(i - 1, k));
      const double dz = k == 0       ? to_border(at(i, 1), at(i, 0), bound.step_z)
                        : k == kLast ? to_border(at(i, kLast - 1), at(i, kLast), bound.step_z)
                                     : std::fabs(at(i, k + 1) - at(i, k - 1));
      c.ramp[i * kBlockDim + k] = kRampVoxels * std::hypot(v, 0.5 * dx, 0.5 * dz);  // ≥ the true one
    }
  if (const BlockClass cls = decide(c, count, v, uniform); cls != BlockClass::Mixed) return cls;
  exact_ramps(block, c);
  return decide(c, count, v, uniform);
}

void Terrain::sample_block(const Block& block, VoxelSample* out) const {
  const double v = block.voxel;
  const bool has_water = m_params.water_level.has_value();
  const double water = m_params.water_level.value_or(0.0);
  Columns c;
  inner_columns(block, c);
  exact_ramps(block, c);
  for (int i = 0; i < kBlockDim; ++i)
    for (int k = 0; k < kBlockDim; ++k) {
      const int n = i * kBlockDim + k;
      const double h = c.H[n], ramp = c.ramp[n];
      const MaterialRule& rule = rule_at(h, slope_degrees(block.first.x + i * v, block.first.z + k * v));
      for (int j = 0; j < kBlockDim; ++j) {
        const double yc = c.y[j], bottom = yc - 0.5 * v;
        VoxelSample& s = out[block_index(i, j, k)];
        // the distance to the surface along its normal, as a ramp: linear across a planar
        // slope, so the trilinear 0.5 iso-surface is the plane
        const float density = float(std::clamp(ground_ramp(h, ramp, yc), 0.0, 1.0));
        if (density > 0.0f) {  // any ground: ground, even if partly under water
          const bool deep = h - yc > m_params.surface_depth;  // depth measured vertically
          s = deep ? VoxelSample{density, int32_t(m_params.bedrock_type), m_params.bedrock_material}
                   : VoxelSample{density, int32_t(rule.type), rule.material};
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
