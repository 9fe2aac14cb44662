// SPEC.md §5: Ebert's cumulus — field function, perturbation, blend, seeded blob placement
// with a flat base at the condensation level and larger blobs low.
#include <worldgen/model/cumulus.h>

#include <algorithm>
#include <cmath>

#include <worldgen/core/param_error.h>
#include <worldgen/core/rng.h>
#include <worldgen/noise/fractal.h>

namespace wg::model {

double blob_field(double r, double b) {
  if (r < 0 || r >= b) return 0.0;
  const double q = r / b;
  if (q <= 1.0 / 3.0) return 1.0 - 3.0 * q * q;
  return 1.5 * (1.0 - q) * (1.0 - q);
}

void CumulusParams::validate() const {
  if (box.empty()) throw ParamError("max", "must exceed min on every axis");
  require_range("clouds", clouds, 1, 1000);
  require_range("blob_count", blob_count, 1, 100000);
  if (!(radius_min > 0 && radius_min <= radius_max && std::isfinite(radius_max)))
    throw ParamError("radius", fmt::format("must be [min, max] with 0 < min <= max, got [{}, {}]", radius_min, radius_max));
  require_range("noise_amplitude", noise_amplitude, 0.0, 1e4);
  require_range("turbulence_amplitude", turbulence_amplitude, 0.0, 1e4);
  if (!(noise_frequency > 0 && noise_frequency <= 1e3))
    throw ParamError("noise_frequency", fmt::format("must be in (0, 1000] 1/m, got {}", noise_frequency));
  require_range("turbulence_octaves", turbulence_octaves, 1, 12);
  require_range("B", B, 0.0, 1.0);
  require_range("max_density", max_density, 0.0, 1e3);
  require_range("k", k, 0.01, 16.0);
  if (base_height && !(*base_height >= box.lo.y && *base_height <= box.hi.y))
    throw ParamError("base_height", fmt::format("must be in [{}, {}] (the box's y range), got {}", box.lo.y, box.hi.y, *base_height));
  for (size_t i = 0; i < blobs.size(); ++i)
    if (!(blobs[i].radius > 0 && std::isfinite(blobs[i].radius)))
      throw ParamError(fmt::format("blobs[{}].radius", i), fmt::format("must be > 0 m, got {}", blobs[i].radius));
}

Cumulus::Cumulus(const CumulusParams& params) : m_params(params), m_perlin(derive_seed(params.seed, "cumulus.noise")) {
  params.validate();
  const Box3d& b = params.box;
  if (params.flat_base) m_base = params.base_height.value_or(b.lo.y + 0.1 * b.extent().y);
  if (params.blobs.empty()) place_blobs();
  else m_blobs = params.blobs;
  // |Noise| ≤ kNoiseBound per component, turbulence ≤ 2·kNoiseBound: a safe bound on |P − V|
  m_displacement = std::sqrt(3.0) * noise::kNoiseBound * (params.noise_amplitude + 2.0 * params.turbulence_amplitude);
}

void Cumulus::place_blobs() {
  // Ebert's cumulus shape: each cloud is a dome over a footprint centre; blob height t is
  // drawn biased low, radii shrink with height, the footprint narrows toward the top.
  const auto& p = m_params;
  const Box3d& b = p.box;
  const double base = p.flat_base ? m_base : b.lo.y;
  Pcg32 rng(derive_seed(p.seed, "cumulus.blobs"));
  for (int c = 0; c < p.clouds; ++c) {
    const double foot = std::min({3.0 * p.radius_max, 0.5 * b.extent().x, 0.5 * b.extent().z});
    const double cx = rng.uniform(b.lo.x + foot, b.hi.x - foot);
    const double cz = rng.uniform(b.lo.z + foot, b.hi.z - foot);
    const double top = b.hi.y - p.radius_min;
    for (int i = 0; i < p.blob_count; ++i) {
      const double t = std::pow(rng.next_double(), 1.6);               // more blobs low
      const double r = p.radius_max - (p.radius_max - p.radius_min) * t;  // larger blobs low
      const double ring = foot * (1.0 - 0.6 * t) * std::sqrt(rng.next_double());
      const double ang = 2.0 * kPi * rng.next_double();
      const double y = std::min(base + 0.35 * r + t * std::max(top - base - 0.35 * r, 0.0), b.hi.y - 0.5 * r);
      m_blobs.push_back({{cx + ring * std::cos(ang), y, cz + ring * std::sin(ang)}, r});
    }
  }
}

float Cumulus::evaluate(const Vec3d& v, std::span<const Blob> blobs) const {
  const auto& p = m_params;
  if (v.y < m_base || blobs.empty()) return 0.0f;  // the flat base
  const Vec3f q = Vec3f(v) * float(p.noise_frequency);
  Vec3d P = v;
  if (p.noise_amplitude > 0) P += Vec3d(noise::vector_noise(m_perlin, q)) * p.noise_amplitude;
  if (p.turbulence_amplitude > 0)
    P += Vec3d(noise::vector_turbulence(m_perlin, q, p.turbulence_octaves)) * p.turbulence_amplitude;
  return shape(P, p.B < 1.0 ? double(noise::turbulence(m_perlin, q, p.turbulence_octaves)) : 0.0, blobs);
}

float Cumulus::shape(const Vec3d& P, double turbulence, std::span<const Blob> blobs) const {
  const auto& p = m_params;
  double d1 = 0.0;
  for (const Blob& blob : blobs) {
    const Vec3d d = P - blob.center;
    const double r2 = dot(d, d);
    if (r2 < blob.radius * blob.radius) d1 += blob_field(std::sqrt(r2), blob.radius);
  }
  if (d1 <= 0.0) return 0.0f;  // the turbulence blend acts inside the blobs only
  const double blend = std::clamp(p.B * d1 + (1.0 - p.B) * turbulence, 0.0, 1.0);
  return float(std::pow(blend * p.max_density, p.k));
}

float Cumulus::density(const Vec3d& v) const { return evaluate(v, m_blobs); }

BlockClass Cumulus::classify(const Box3d& box, VoxelSample&) const {
  if (box.hi.y < m_base || m_params.max_density <= 0.0) return BlockClass::Empty;
  for (const Blob& blob : m_blobs) {
    // distance from the blob centre to the box, against radius + displacement bound
    const Vec3d c = max(box.lo, min(blob.center, box.hi));
    const double reach = blob.radius + m_displacement;
    const Vec3d d = c - blob.center;
    if (dot(d, d) < reach * reach) return BlockClass::Mixed;
  }
  return BlockClass::Empty;
}

void Cumulus::sample_block(const Block& block, VoxelSample* out) const {
  // blobs that can reach this block, so the per-voxel sum stays short
  const Box3d bb = block.bounds();
  std::vector<Blob> near;
  for (const Blob& blob : m_blobs) {
    const Vec3d c = max(bb.lo, min(blob.center, bb.hi)), d = c - blob.center;
    const double reach = blob.radius + m_displacement;
    if (dot(d, d) < reach * reach) near.push_back(blob);
  }
  std::fill(out, out + kBlockVoxels, VoxelSample{});
  if (near.empty()) return;
  const auto& p = m_params;
  // batched noise over the block: the perturbation's three noises and three turbulences,
  // and δ2's turbulence, each one SIMD call per octave over the 512 positions
  constexpr int N = kBlockVoxels;
  float qx[N], qy[N], qz[N], sx[N], sy[N], sz[N], nv[N];
  float disp[3][N], turb[N];
  const auto f = float(p.noise_frequency);
  for (int n = 0; n < N; ++n) {
    const Vec3f q = Vec3f(block.first + Vec3d((n >> 6) & 7, (n >> 3) & 7, n & 7) * block.voxel) * f;
    qx[n] = q.x;
    qy[n] = q.y;
    qz[n] = q.z;
  }
  const auto turbulence_into = [&](const Vec3f& offset, float* acc) {
    std::fill(acc, acc + N, 0.0f);
    float scale = 1.0f;
    for (int o = 0; o < p.turbulence_octaves; ++o, scale *= 2.0f) {
      for (int n = 0; n < N; ++n) {
        sx[n] = (qx[n] + offset.x) * scale;
        sy[n] = (qy[n] + offset.y) * scale;
        sz[n] = (qz[n] + offset.z) * scale;
      }
      m_perlin.noise3(sx, sy, sz, nv, N);
      for (int n = 0; n < N; ++n) acc[n] += std::fabs(nv[n]) / scale;
    }
  };
  for (auto& c : disp) std::fill(c, c + N, 0.0f);
  for (int c = 0; c < 3; ++c) {
    const Vec3f off = noise::kDecorrelate[c];
    if (p.noise_amplitude > 0) {
      for (int n = 0; n < N; ++n) {
        sx[n] = qx[n] + off.x;
        sy[n] = qy[n] + off.y;
        sz[n] = qz[n] + off.z;
      }
      m_perlin.noise3(sx, sy, sz, nv, N);
      for (int n = 0; n < N; ++n) disp[c][n] += float(p.noise_amplitude) * nv[n];
    }
    if (p.turbulence_amplitude > 0) {
      turbulence_into(off, turb);
      for (int n = 0; n < N; ++n) disp[c][n] += float(p.turbulence_amplitude) * turb[n];
    }
  }
  if (p.B < 1.0) turbulence_into({0.0f, 0.0f, 0.0f}, turb);
  for (int n = 0; n < N; ++n) {
    const Vec3d v = block.first + Vec3d((n >> 6) & 7, (n >> 3) & 7, n & 7) * block.voxel;
    if (v.y < m_base) continue;  // the flat base
    const float d = shape(v + Vec3d(disp[0][n], disp[1][n], disp[2][n]), p.B < 1.0 ? double(turb[n]) : 0.0, near);
    if (d > 0.0f) out[n] = {d, int32_t(ElementType::Cloud), p.material};
  }
}

}  // namespace wg::model
