// The trackers' estimators against exact transmittance (SPEC §6a): delta tracking's escape
// probability and ratio tracking's mean both equal exp(−τ) on heterogeneous grids — nearest
// and trilinear, one volume and two overlapping, and the homogeneous water medium — within
// three standard errors. τ comes from an independent quadrature of the baked voxels.
#include <worldgen/render/media.h>

#include <cmath>

#include <gtest/gtest.h>

#include <worldgen/render/test_scenes.h>

namespace wg::render {
namespace {

using testing::bake_field;
using testing::WavyCloud;

// τ along o + t·d over [0, L] by fine midpoint quadrature of the baked voxels (nearest or a
// trilinear blend of voxel centres with indices clamped to the lattice)
double optical_depth(const volume::BakedVolume& v, float sigma_t, bool trilinear, const Vec3f& o, const Vec3f& d, double L) {
  const auto& lat = v.lattice();
  const int n = 200000;
  double tau = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vec3d p = Vec3d(o) + Vec3d(d) * ((i + 0.5) * L / n);
    const Vec3d q = (p - lat.origin) / lat.voxel;
    if (q.x < 0 || q.y < 0 || q.z < 0 || q.x >= lat.dims.x || q.y >= lat.dims.y || q.z >= lat.dims.z) continue;
    double dens = 0.0;
    if (!trilinear) {
      dens = v.at(p).density;
    } else {
      const Vec3d x = q - Vec3d(0.5);
      const Vec3i b(int(std::floor(x.x)), int(std::floor(x.y)), int(std::floor(x.z)));
      const Vec3d f = x - Vec3d(b);
      for (int c = 0; c < 8; ++c) {
        Vec3i idx(b.x + (c & 1), b.y + ((c >> 1) & 1), b.z + ((c >> 2) & 1));
        idx = {std::clamp(idx.x, 0, lat.dims.x - 1), std::clamp(idx.y, 0, lat.dims.y - 1), std::clamp(idx.z, 0, lat.dims.z - 1)};
        const double w = ((c & 1) ? f.x : 1 - f.x) * (((c >> 1) & 1) ? f.y : 1 - f.y) * (((c >> 2) & 1) ? f.z : 1 - f.z);
        dens += w * double(v.at_index(idx).density);
      }
    }
    tau += dens * double(sigma_t) * L / n;
  }
  return tau;
}

struct Estimate {
  double mean, se;
};

// delta tracking: the fraction of rays with no real collision before L
Estimate escape(MediaTracker& tr, const Vec3f& o, const Vec3f& d, float L, int32_t water, int n) {
  int escaped = 0;
  for (int i = 0; i < n; ++i) {
    Sampler s(7, uint64_t(i), 0);
    bool collided = false;
    tr.track(o, d, L, water, s, [&](float, const Vec3f& p, float sigma_maj) {
      const float st = max_channel(tr.at(p, water).sigma_t());
      EXPECT_LE(st, sigma_maj * (1 + 1e-5f)) << "the majorant must bound sigma_t";
      if (s.get1d() < st / sigma_maj) {
        collided = true;
        return false;
      }
      return true;
    });
    escaped += collided ? 0 : 1;
  }
  const double p = double(escaped) / n;
  return {p, std::sqrt(std::max(p * (1 - p), 1e-12) / n)};
}

// ratio tracking: the mean of the product of (1 − σ_t/σ̄) over tentative collisions
Estimate ratio(MediaTracker& tr, const Vec3f& o, const Vec3f& d, float L, int32_t water, int n) {
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < n; ++i) {
    Sampler s(11, uint64_t(i), 0);
    double T = 1.0;
    tr.track(o, d, L, water, s, [&](float, const Vec3f& p, float sigma_maj) {
      T *= 1.0 - double(max_channel(tr.at(p, water).sigma_t())) / double(sigma_maj);
      return true;
    });
    sum += T;
    sum2 += T * T;
  }
  const double m = sum / n;
  return {m, std::sqrt(std::max(sum2 / n - m * m, 0.0) / n)};
}

TEST(Tracking, DeltaAndRatioTrackingMatchExpMinusTauOnAHeterogeneousGrid) {
  const Vec3d c(0.3, -0.2, 0.5);
  const WavyCloud field(c, 6.0, 3.1);
  const auto baked = bake_field(field, {c - Vec3d(6.5), c + Vec3d(6.5)}, 0.25);
  // both lookups: the NanoVDB tree and the dense copy of small volumes
  for (const auto& [filter, dense] : {std::pair{volume::Filter::Nearest, false}, std::pair{volume::Filter::Trilinear, false},
                                     std::pair{volume::Filter::Nearest, true}, std::pair{volume::Filter::Trilinear, true}}) {
    RenderScene scene = testing::empty_scene(4, 4, {0, 0, -10}, {0, 0, 0}, 30, {0, 0, 0});
    scene.materials = {Material{.sigma_s = Rgb(0.3f), .sigma_a = Rgb(0.1f)}};
    scene.volumes.push_back(std::make_unique<volume::RenderVolume>(*baked));
    scene.geometry->commit();
    MemoryBudget budget(0, 0, "");
    const Media media(scene, filter, budget, dense);
    ASSERT_EQ(media.dense(0).density.empty(), !dense);
    ASSERT_EQ(media.cloud_volumes().size(), 1u);
    MediaTracker tr(media);
    // rays through the cloud at several offsets and directions (τ from ~0.3 to ~5)
    for (int r = 0; r < 4; ++r) {
      // (off the voxel planes: a ray along a voxel edge has no defined nearest density)
      const Vec3f o = Vec3f(c) + Vec3f(-9.0f, 0.7f * float(r) - 1.513f, 0.9f * float(r) - 1.037f);
      const Vec3f d = normalize(Vec3f(1.0f, 0.05f * float(r), -0.08f * float(r)));
      const float L = 18.0f;
      const double tau = optical_depth(*baked, 0.4f, filter == volume::Filter::Trilinear, o, d, L);
      const double T = std::exp(-tau);
      const Estimate e = escape(tr, o, d, L, -1, 40000), q = ratio(tr, o, d, L, -1, 20000);
      EXPECT_NEAR(e.mean, T, 3 * e.se + 1e-4) << "delta tracking, ray " << r << " τ " << tau;
      EXPECT_NEAR(q.mean, T, 3 * q.se + 1e-4) << "ratio tracking, ray " << r << " τ " << tau;
      EXPECT_GT(tau, 0.2);
    }
  }
}

TEST(Tracking, OverlappingVolumesAndWaterAddUp) {
  const WavyCloud a({0, 0, 0}, 4.0, 2.3), b({1.5, 0.5, 0}, 3.0, 1.7);
  const auto ba = bake_field(a, {Vec3d(-4.5), Vec3d(4.5)}, 0.3), bb = bake_field(b, {Vec3d(-2, -3, -3.5), Vec3d(5, 4, 3.5)}, 0.2);
  RenderScene scene = testing::empty_scene(4, 4, {0, 0, -10}, {0, 0, 0}, 30, {0, 0, 0});
  scene.materials = {Material{.sigma_s = Rgb(0.5f), .sigma_a = Rgb(0.0f)}, Material{.sigma_s = Rgb(0.05f), .sigma_a = Rgb(0.15f)}};
  scene.volumes.push_back(std::make_unique<volume::RenderVolume>(*ba));
  scene.volumes.push_back(std::make_unique<volume::RenderVolume>(*bb));
  scene.geometry->commit();
  MemoryBudget budget(0, 0, "");
  const Media media(scene, volume::Filter::Nearest, budget);
  MediaTracker tr(media);
  const Vec3f o(-7.0f, 0.3f, 0.2f), d = normalize(Vec3f(1.0f, 0.02f, 0.01f));
  const float L = 14.0f;
  // both volumes use material 0 (the bake gives material 0); the water medium is material 1
  const double tau = optical_depth(*ba, 0.5f, false, o, d, L) + optical_depth(*bb, 0.5f, false, o, d, L);
  const Estimate e = escape(tr, o, d, L, -1, 40000), q = ratio(tr, o, d, L, -1, 20000);
  EXPECT_NEAR(e.mean, std::exp(-tau), 3 * e.se + 1e-4);
  EXPECT_NEAR(q.mean, std::exp(-tau), 3 * q.se + 1e-4);
  // inside water (material 1, σ_t 0.2 everywhere) the same rays add e^{−0.2 L}
  const double tw = tau + 0.2 * double(L);
  const Estimate ew = escape(tr, o, d, L, 1, 40000), qw = ratio(tr, o, d, L, 1, 20000);
  EXPECT_NEAR(ew.mean, std::exp(-tw), 3 * ew.se + 1e-5);
  EXPECT_NEAR(qw.mean, std::exp(-tw), 3 * qw.se + 1e-5);
}

TEST(Tracking, MajorantsBoundTheMediumEverywhere) {
  const testing::GaussianCloud field({0, 0, 0}, 1.8);
  const auto baked = bake_field(field, {Vec3d(-5.2), Vec3d(5.2)}, 0.2);
  for (const auto filter : {volume::Filter::Nearest, volume::Filter::Trilinear}) {
    RenderScene scene = testing::empty_scene(4, 4, {0, 0, -10}, {0, 0, 0}, 30, {0, 0, 0});
    scene.materials = {Material{.sigma_s = Rgb(0.2f, 0.3f, 0.9f), .sigma_a = Rgb(0.1f)}};
    scene.volumes.push_back(std::make_unique<volume::RenderVolume>(*baked));
    scene.geometry->commit();
    MemoryBudget budget(0, 0, "");
    const Media media(scene, filter, budget, false);
    EXPECT_TRUE(media.chromatic());
    MediaTracker tr(media);
    const auto& g = media.majorants(0);
    Pcg32 rng(5);
    double sum_st = 0.0, sum_maj = 0.0;
    int n = 0;
    for (int i = 0; i < 200000; ++i) {
      const Vec3f p(float(rng.uniform(-5.2, 5.2)), float(rng.uniform(-5.2, 5.2)), float(rng.uniform(-5.2, 5.2)));
      const Vec3d q = (Vec3d(p) - g.origin) / g.cell;
      const Vec3i cell(int(q.x), int(q.y), int(q.z));
      if (cell.x >= g.dims.x || cell.y >= g.dims.y || cell.z >= g.dims.z) continue;
      const float maj = g.sigma[g.index(cell.x, cell.y, cell.z)], st = max_channel(tr.at(p, -1).sigma_t());
      ASSERT_LE(st, maj * (1 + 1e-5f)) << p.x << "," << p.y << "," << p.z;
      sum_st += double(st);
      sum_maj += double(maj);
      ++n;
    }
    // and much tighter than one majorant for the whole volume: delta tracking's steps go as
    // ∫σ̄, so ∫σ_t/∫σ̄ is the share of steps that meet real matter
    const double tight = sum_st / sum_maj, global = sum_st / (double(g.max_sigma) * n);
    EXPECT_GT(tight, 2.0 * global) << "majorant tightness " << tight << " vs one global majorant " << global << " filter " << int(filter);
  }
}

}  // namespace
}  // namespace wg::render
