// volpath against answers known in closed form (SPEC §6a): the white furnace (an albedo-1
// medium under a uniform sky returns the sky, grey or chromatic), emission σ_a·L_e tending to
// L_e, single scattering from a thin slab at max_depth 2, Beer–Lambert at max_depth 1, and
// the same image with 1 and 2 threads.
#include <worldgen/render/integrator.h>

#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include <worldgen/core/parallel.h>
#include <worldgen/render/bsdf.h>
#include <worldgen/render/phase.h>
#include <worldgen/render/test_scenes.h>

namespace wg::render {
namespace {

using testing::bake_box;
using testing::empty_scene;

Film render_with(const RenderScene& s, RenderSettings set, RenderStats& st) { return render(s, set, st); }

float px(const Film& f, int x, int y, int c) { return f.rgb[(size_t(y) * size_t(f.width) + size_t(x)) * 3 + size_t(c)]; }

// block means of 8×8 pixels and the standard error of one block's mean from the pixel spread
void blocks(const Film& f, int c, std::vector<double>& means, double& se) {
  double sum = 0, sum2 = 0;
  const int n = f.width * f.height;
  for (int i = 0; i < n; ++i) {
    const double v = f.rgb[size_t(i) * 3 + size_t(c)];
    sum += v;
    sum2 += v * v;
  }
  const double var = sum2 / n - (sum / n) * (sum / n);
  se = std::sqrt(std::max(var, 0.0) / 64.0);
  means.clear();
  for (int by = 0; by + 8 <= f.height; by += 8)
    for (int bx = 0; bx + 8 <= f.width; bx += 8) {
      double m = 0;
      for (int y = by; y < by + 8; ++y)
        for (int x = bx; x < bx + 8; ++x) m += double(px(f, x, y, c));
      means.push_back(m / 64.0);
    }
}

TEST(Volpath, WhiteFurnaceReturnsTheSkyGreyAndChromatic) {
  const testing::WavyCloud field({0, 0, 0}, 3.0, 1.7);
  const auto baked = testing::bake_field(field, {Vec3d(-3.2), Vec3d(3.2)}, 0.1);
  const Rgb sky(0.3f, 0.6f, 0.9f);
  for (const Rgb& sigma_s : {Rgb(4.0f), Rgb(1.0f, 4.0f, 9.0f)}) {
    RenderScene s = empty_scene(32, 32, {0, 0, -9}, {0, 0, 0}, 40.0f, sky);
    s.materials = {Material{.sigma_s = sigma_s, .sigma_a = Rgb(0.0f), .g = 0.6f}};
    s.volumes.push_back(std::make_unique<volume::RenderVolume>(*baked));
    s.geometry->commit();
    RenderStats st;
    const Film f = render_with(s, {.integrator = "volpath", .spp = 64, .max_depth = -1, .seed = 3}, st);
    EXPECT_GT(st.scatter_events, uint64_t(32 * 32 * 64)) << "the medium must scatter (a furnace test needs it)";
    for (int c = 0; c < 3; ++c) {
      std::vector<double> means;
      double se;
      blocks(f, c, means, se);
      EXPECT_LT(se, 0.05 * double(sky[c])) << "noise";
      for (double m : means) EXPECT_NEAR(m, sky[c], 4 * se + 1e-4) << "channel " << c << " sigma_s " << sigma_s[c];
    }
  }
}

TEST(Volpath, EmissionTendsToTheEmittedRadiance) {
  // a homogeneous emitting, absorbing slab of depth D seen straight through, black sky:
  // L = L_e (1 − e^{−σ_a D}) per channel, for any max_depth ≥ 1
  const Rgb Le(1.0f, 0.5f, 0.25f), sigma_a(0.4f, 1.5f, 6.0f);
  const float D = 1.5f;
  for (int max_depth : {1, -1}) {
    for (const char* integrator : {"volpath", "raycast"}) {
      RenderScene s = empty_scene(9, 9, {0.0f, 0.0f, -5.0f}, {0.0f, 0.0f, 0.0f}, 2.0f, {0, 0, 0});
      s.materials = {Material{.sigma_s = Rgb(0.0f), .sigma_a = sigma_a, .emission = Le}};
      s.volumes.push_back(std::make_unique<volume::RenderVolume>(*bake_box({{-3, -3, 0}, {3, 3, D}}, 0.25, 1.0, 0)));
      s.geometry->commit();
      RenderStats st;
      const Film f = render_with(s, {.integrator = integrator, .spp = 256, .max_depth = max_depth}, st);
      for (int c = 0; c < 3; ++c) {
        const float expect = Le[c] * (1.0f - std::exp(-sigma_a[c] * D));
        // volpath's estimate at every tentative collision: SE from the 81 pixels
        double sum = 0, sum2 = 0;
        for (int i = 0; i < 81; ++i) {
          sum += double(f.rgb[size_t(i) * 3 + size_t(c)]);
          sum2 += double(f.rgb[size_t(i) * 3 + size_t(c)]) * double(f.rgb[size_t(i) * 3 + size_t(c)]);
        }
        const double mean = sum / 81, se = std::sqrt(std::max(sum2 / 81 - mean * mean, 0.0) / 81);
        EXPECT_NEAR(mean, expect, 4 * se + 2e-3 * double(expect)) << integrator << " channel " << c << " max_depth " << max_depth;
        EXPECT_LT(mean, double(Le[c]) * 1.001) << "never above L_e";
      }
    }
  }
}

TEST(Volpath, ThinSlabSingleScatteringMatchesItsClosedForm) {
  // as the raycast test: seen straight down, sun at zenith cosine μ, black sky and ground
  for (const auto& [g, sigma_s, mu] : {std::tuple{0.0f, 0.05f, 1.0f}, std::tuple{0.6f, 0.08f, 0.8f}, std::tuple{-0.3f, 0.2f, 0.6f}}) {
    const float sigma_a = 0.01f, h = 4.0f;
    RenderScene s = empty_scene(8, 8, {0.0f, 30.0f, 0.0f}, {0.0f, 0.0f, 0.0001f}, 1.0f, {0, 0, 0});
    s.materials = {Material{.sigma_s = Rgb(sigma_s), .sigma_a = Rgb(sigma_a), .g = g}};
    const Vec3f sun = normalize(Vec3f(std::sqrt(1 - mu * mu), mu, 0.0f));
    s.lights = {Light{.kind = Light::Kind::Sun, .direction = sun, .power = {3, 3, 3}}};
    s.volumes.push_back(std::make_unique<volume::RenderVolume>(*bake_box({{-20, 0, -20}, {20, h, 20}}, 0.25, 1.0, 0)));
    s.geometry->commit();
    RenderStats st;
    const Film f = render_with(s, {.integrator = "volpath", .spp = 4096, .max_depth = 2}, st);
    const Vec3f d = s.camera.direction(4.0f, 4.0f);
    const float st_ = sigma_s + sigma_a, k = st_ * (1.0f / -d.y + 1.0f / mu);
    const float expect = sigma_s * henyey_greenstein(dot(sun, d), g) * 3.0f * (1 - std::exp(-k * h / (1.0f / -d.y))) / k * (1.0f / -d.y);
    double sum = 0, sum2 = 0;
    for (int i = 0; i < 64; ++i) {
      const double v = f.rgb[size_t(i) * 3];
      sum += v;
      sum2 += v * v;
    }
    const double mean = sum / 64, se = std::sqrt(std::max(sum2 / 64 - mean * mean, 0.0) / 64);
    EXPECT_NEAR(mean, expect, 4 * se + 0.01 * double(expect)) << "g " << g << " mu " << mu;
  }
}

TEST(Volpath, BeerLambertAtDepthOneAndAMirrorSeesTheSky) {
  // max_depth 1: only what reaches the camera unscattered — the sky through the medium
  const float sigma = 0.3f, depth = 4.0f;
  RenderScene s = empty_scene(16, 16, {0.5f, 0.5f, -20.0f}, {0.5f, 0.5f, 0.0f}, 3.0f, {1, 1, 1});
  s.materials = {Material{.sigma_s = Rgb(0.2f), .sigma_a = Rgb(sigma - 0.2f)}};
  s.volumes.push_back(std::make_unique<volume::RenderVolume>(*bake_box({{-2, -2, 0}, {3, 3, depth}}, 0.5, 1.0, 0)));
  s.geometry->commit();
  RenderStats st;
  const Film f = render_with(s, {.integrator = "volpath", .spp = 64, .max_depth = 1}, st);
  double sum = 0;
  for (int i = 0; i < 256; ++i) sum += double(f.rgb[size_t(i) * 3 + 1]);
  // delta tracking's escape probability: a binomial per path, 16384 paths
  const double T = std::exp(-double(sigma * depth)), se = std::sqrt(T * (1 - T) / 16384.0);
  EXPECT_NEAR(sum / 256, T, 4 * se);
  // a perfect mirror (kr = 1) at depth 2 shows the uniform sky exactly
  RenderScene m = empty_scene(15, 15, {0, 0, -6}, {0, 0, 0}, 20.0f, {0.2f, 0.5f, 0.8f});
  m.materials = {Material{.color = {0, 0, 0}, .kd = 0.0f, .kr = 1.0f}};
  m.geometry->add_sphere({0, 0, 0}, 1.0f, 0);
  m.geometry->commit();
  const Film mf = render_with(m, {.integrator = "volpath", .spp = 4, .max_depth = 2}, st);
  EXPECT_NEAR(px(mf, 7, 7, 1), 0.5f, 1e-5f);
  EXPECT_NEAR(px(mf, 7, 7, 2), 0.8f, 1e-5f);
}

TEST(Volpath, SameImageWithOneAndTwoThreads) {
  const auto run = [](int threads) {
    ThreadLimit limit(threads);
    RenderScene s = empty_scene(40, 24, {0, 3, -12}, {0, 1, 0}, 50.0f, {0.3f, 0.5f, 0.9f});
    s.materials = {Material{.color = {0.6f, 0.5f, 0.4f}, .kd = 0.7f, .ks = 0.3f}, Material{.sigma_s = Rgb(0.3f, 0.4f, 0.5f), .sigma_a = Rgb(0.02f), .g = 0.5f},
                   Material{.kd = 0.0f, .kt = 1.0f, .ior = 1.5f}};
    s.lights = {Light{.direction = normalize(Vec3f(0.3f, 1, -0.2f)), .power = {3, 3, 3}}};
    s.geometry->add_plane({0, 0, 0}, {0, 1, 0}, 0);
    s.geometry->add_sphere({1.5f, 1, 0}, 1.0f, 2);
    s.volumes.push_back(std::make_unique<volume::RenderVolume>(*bake_box({{-3, 0.5, -1}, {0, 3, 2}}, 0.2, 1.0, 1)));
    s.geometry->commit();
    RenderStats st;
    return render(s, {.integrator = "volpath", .spp = 8, .max_depth = -1, .seed = 42}, st).rgb;
  };
  const auto a = run(1), b = run(2);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(float)));
}

TEST(Volpath, AWindowHoldsTheWholeImagesPixelsBitForBit) {
  RenderScene s = empty_scene(40, 24, {0, 3, -12}, {0, 1, 0}, 50.0f, {0.3f, 0.5f, 0.9f});
  s.materials = {Material{.color = {0.6f, 0.5f, 0.4f}}, Material{.sigma_s = Rgb(0.3f, 0.4f, 0.5f), .sigma_a = Rgb(0.02f), .g = 0.5f}};
  s.lights = {Light{.direction = normalize(Vec3f(0.3f, 1, -0.2f)), .power = {3, 3, 3}}};
  s.geometry->add_plane({0, 0, 0}, {0, 1, 0}, 0);
  s.volumes.push_back(std::make_unique<volume::RenderVolume>(*bake_box({{-3, 0.5, -1}, {0, 3, 2}}, 0.2, 1.0, 1)));
  s.geometry->commit();
  RenderSettings set{.integrator = "volpath", .spp = 7, .max_depth = -1, .seed = 3};
  RenderStats st;
  const Film whole = render(s, set, st);
  set.window = {11, 5, 30, 21};
  const Film w = render(s, set, st);
  ASSERT_EQ(w.rgb.size(), size_t(19 * 16 * 3));
  for (int y = 0; y < 16; ++y)
    EXPECT_EQ(0, std::memcmp(&w.rgb[size_t(y) * 19 * 3], &whole.rgb[(size_t(5 + y) * 40 + 11) * 3], 19 * 3 * sizeof(float))) << "row " << y;
}

}  // namespace
}  // namespace wg::render

namespace wg::render {
namespace {

// A flat lake: rock below y = 0, water up to y = D, air above (densities linear in y so both
// iso-surfaces are exact planes).
class Lake final : public model::Field {
 public:
  Lake(double depth, double voxel) : m_d(depth), m_v(voxel) {}
  model::BlockClass classify(const Box3d&, model::VoxelSample&) const override { return model::BlockClass::Mixed; }
  void sample_block(const model::Block& b, model::VoxelSample* out) const override {
    for (int i = 0; i < model::kBlockDim; ++i)
      for (int j = 0; j < model::kBlockDim; ++j)
        for (int k = 0; k < model::kBlockDim; ++k) {
          const double y = b.first.y + j * b.voxel;
          const double rock = std::clamp(0.5 - y / m_v, 0.0, 1.0), water = std::clamp(0.5 + (m_d - y) / m_v, 0.0, 1.0);
          model::VoxelSample& s = out[model::block_index(i, j, k)];
          if (rock > 0) s = {float(rock), int32_t(model::ElementType::Rock), 0};
          else if (water > 0) s = {float(water), int32_t(model::ElementType::Water), 1};
          else s = {};
        }
  }

 private:
  double m_d, m_v;
};

TEST(Volpath, TheSunLightsALakeBedThroughItsSurface) {
  // black sky, looking straight down at a lake bed of albedo ρ under depth D: the bed gets
  // E·(1 − F(θ_s))·cos θ_s·e^{−σ_a D / cos θ_w} (Snell: sin θ_w = sin θ_s / n), and is seen
  // through (1 − F0)·e^{−σ_a D} with the radiance's 1/n² on leaving the denser medium
  const double D = 2.0, n = 1.333, a = 0.3, rho = 0.6;
  const Lake lake(D, 0.25);
  const auto baked = testing::bake_field(lake, {{-12, -2, -12}, {12, 4, 12}}, 0.25);
  for (const double elevation : {90.0, 50.0}) {
    const double th = radians(90.0 - elevation), cos_s = std::cos(th), sin_w = std::sin(th) / n, cos_w = std::sqrt(1 - sin_w * sin_w);
    RenderScene s = testing::empty_scene(8, 8, {0.1f, 10.0f, 0.1f}, {0.1f, 0.0f, 0.10001f}, 2.0f, {0, 0, 0});
    s.materials = {Material{.color = Rgb(float(rho))}, Material{.kd = 0.0f, .kt = 1.0f, .ior = float(n), .sigma_s = Rgb(0.0f),
                                                               .sigma_a = Rgb(float(a))}};
    s.lights = {Light{.kind = Light::Kind::Sun, .direction = Vec3f(Vec3d(std::sin(th), cos_s, 0.0)), .power = {1, 1, 1}}};
    s.volumes.push_back(std::make_unique<volume::RenderVolume>(*baked));
    s.geometry->commit();
    RenderStats st;
    const Film f = render(s, {.integrator = "volpath", .spp = 256, .max_depth = -1}, st);
    const float Fs = fresnel_dielectric(float(cos_s), float(n));
    const double F0 = ((n - 1) / (n + 1)) * ((n - 1) / (n + 1));
    const double expect = rho / kPi * (1 - double(Fs)) * cos_s * std::exp(-a * D / cos_w) * (1 - F0) * std::exp(-a * D) / (n * n);
    double sum = 0, sum2 = 0;
    for (int i = 0; i < 64; ++i) {
      const double v = f.rgb[size_t(i) * 3];
      sum += v;
      sum2 += v * v;
    }
    const double mean = sum / 64, se = std::sqrt(std::max(sum2 / 64 - mean * mean, 0.0) / 64);
    EXPECT_NEAR(mean, expect, 4 * se + 0.01 * expect) << "sun elevation " << elevation;
  }
}

}  // namespace
}  // namespace wg::render
