// SPEC.md §4: the cloud layer's three fuzzy zones and per-zone falloff.
#include <worldgen/model/cloud_layer.h>

#include <algorithm>
#include <cmath>

#include <worldgen/core/param_error.h>
#include <worldgen/core/rng.h>

namespace wg::model {

void CloudLayerParams::validate() const {
  if (box.empty()) throw ParamError("max", "must exceed min on every axis");
  if (!(y0 >= box.lo.y && y0 < y1 && y1 <= box.hi.y))
    throw ParamError("y0", fmt::format("need min.y ({}) <= y0 < y1 <= max.y ({}), got y0 = {}, y1 = {}", box.lo.y, box.hi.y, y0, y1));
  require_range("lower", lower, 0.0, y1 - y0);
  require_range("upper", upper, 0.0, y1 - y0 - lower);
  require_range("n_lower", n_lower, 0.0, 16.0);
  require_range("n_upper", n_upper, 0.0, 16.0);
  require_range("coverage", coverage, -2.0, 2.0);
  require_range("density", density, 0.0, 1e3);
  require_range("edge_falloff", edge_falloff, 0.0, 1e6);
  try {
    fbm.validate();
  } catch (const ParamError& e) {
    throw ParamError("fbm." + e.field(), e.message());
  }
}

CloudLayer::CloudLayer(const CloudLayerParams& params)
    : m_params(params), m_fbm(params.fbm, params.seed), m_perlin01(derive_seed(params.seed, "cloud_layer.noise01")) {
  params.validate();
}

double CloudLayer::zone(double y, bool& outer) const {
  const auto& p = m_params;
  outer = false;
  if (y < p.y0 || y > p.y1) return 0.0;
  const double s_lo = y - p.y0, s_hi = p.y1 - y;
  outer = s_lo < p.lower || s_hi < p.upper;
  if (s_lo < p.lower) return std::pow(s_lo / p.lower, p.n_lower);
  if (s_hi < p.upper) return std::pow(s_hi / p.upper, p.n_upper);
  return 1.0;
}

double CloudLayer::zone_factor(double y) const {
  bool outer;
  return zone(y, outer);
}

float CloudLayer::density(const Vec3d& p) const { return from_fbm(p, m_fbm.eval3(Vec3f(p))); }

float CloudLayer::from_fbm(const Vec3d& p, float fbm) const {
  const auto& c = m_params;
  if (p.y < c.y0 || p.y > c.y1 || p.x < c.box.lo.x || p.x > c.box.hi.x || p.z < c.box.lo.z || p.z > c.box.hi.z) return 0.0f;
  const double base = std::max(double(fbm) + c.coverage, 0.0);
  if (base <= 0.0) return 0.0f;
  bool outer;
  const double falloff = zone(p.y, outer);
  double d = base;
  if (outer) {
    // outer zones: (s/ΔZ)^n · base · noise01 on a decorrelated domain
    const Vec3f q01 = Vec3f(p) * float(c.fbm.frequency) + noise::kDecorrelate[1];
    d = falloff * base * 0.5 * (double(m_perlin01(q01)) + 1.0);
  }
  if (c.edge_falloff > 0.0) {
    // fade toward the box's four sides (smoothstep of the distance to the nearest side)
    const double e = std::min({p.x - c.box.lo.x, c.box.hi.x - p.x, p.z - c.box.lo.z, c.box.hi.z - p.z}) / c.edge_falloff;
    const double s = std::clamp(e, 0.0, 1.0);
    d *= s * s * (3.0 - 2.0 * s);
  }
  return float(c.density * d);
}

BlockClass CloudLayer::classify(const Box3d& box, VoxelSample&) const {
  if (box.hi.y < m_params.y0 || box.lo.y > m_params.y1 || m_params.density <= 0.0) return BlockClass::Empty;
  return BlockClass::Mixed;
}

void CloudLayer::sample_block(const Block& block, VoxelSample* out) const {
  // batched: one fBm call over the block's 512 positions, then the zone factors
  float x[kBlockVoxels], y[kBlockVoxels], z[kBlockVoxels], f[kBlockVoxels];
  for (int i = 0; i < kBlockDim; ++i)
    for (int j = 0; j < kBlockDim; ++j)
      for (int k = 0; k < kBlockDim; ++k) {
        const int n = block_index(i, j, k);
        const Vec3f q(block.first + Vec3d(i, j, k) * block.voxel);
        x[n] = q.x;
        y[n] = q.y;
        z[n] = q.z;
      }
  m_fbm.eval3(x, y, z, nullptr, f, kBlockVoxels);
  for (int i = 0; i < kBlockDim; ++i)
    for (int j = 0; j < kBlockDim; ++j)
      for (int k = 0; k < kBlockDim; ++k) {
        const int n = block_index(i, j, k);
        const float d = from_fbm(block.first + Vec3d(i, j, k) * block.voxel, f[n]);
        out[n] = d > 0.0f ? VoxelSample{d, int32_t(ElementType::Cloud), m_params.material} : VoxelSample{};
      }
}

}  // namespace wg::model
