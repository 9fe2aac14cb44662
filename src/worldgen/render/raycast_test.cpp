// The paper's hybrid ray tracer against scenes with known answers (SPEC.md §6): Beer–Lambert
// transmittance through one and two overlapping boxes, a sphere's shadow where geometry puts
// it, a mirror reflecting a known colour, iso-surfaces within half a voxel, single
// scattering from a thin slab against its closed form, a cloud's shadow on the ground, and
// bit-identical images with 1 and 2 threads.
#include <worldgen/render/integrator.h>
#include <worldgen/render/phase.h>

#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include <worldgen/core/error.h>
#include <worldgen/core/parallel.h>
#include <worldgen/model/constant.h>
#include <worldgen/model/field.h>
#include <worldgen/volume/volume.h>

namespace wg::render {
namespace {

using model::ElementType;

std::unique_ptr<volume::RenderVolume> medium_box(const Box3d& box, double voxel, double density, int32_t material,
                                                 ElementType type = ElementType::Cloud) {
  const model::Constant c({.density = density, .type = type, .material = material});
  const auto baked = volume::bake(c, volume::Lattice::fit(box, voxel), {}, {"box", {}});
  return std::make_unique<volume::RenderVolume>(*baked);
}

Film render_raycast(const RenderScene& s, RenderSettings set, RenderStats& st) {
  set.integrator = "raycast";
  return render(s, set, st);
}

RenderScene empty_scene(int w, int h, Vec3f pos, Vec3f look, float fov, Vec3f sky) {
  RenderScene s;
  s.camera = {pos, look, {0, 1, 0}, fov, w, h};
  s.sky = {sky, sky};
  s.geometry = std::make_unique<geometry::GeometryScene>();
  return s;
}

float at(const std::vector<float>& v, const Film& f, int x, int y, int c = 0, int channels = 1) {
  return v[(size_t(y) * size_t(f.width) + size_t(x)) * size_t(channels) + size_t(c)];
}

TEST(Raycast, BeerLambertThroughOneAndTwoOverlappingBoxes) {
  for (const auto& [sigma, depth] : {std::pair{0.05f, 4.0}, std::pair{0.3f, 4.0}, std::pair{0.3f, 10.0}, std::pair{1.2f, 2.5}}) {
    RenderScene s = empty_scene(33, 33, {0.5f, 0.5f, -20.0f}, {0.5f, 0.5f, 0.0f}, 5.0f, {1, 1, 1});
    s.materials = {Material{.sigma_s = Rgb(0.0f), .sigma_a = Rgb(sigma)}};
    s.volumes.push_back(medium_box({{-2, -2, 0}, {3, 3, depth}}, 0.5, 1.0, 0));
    s.geometry->commit();
    RenderStats st;
    const Film f = render_raycast(s, {.spp = 1, .aov_transmittance = true}, st);
    const float expect = std::exp(-sigma * float(depth));
    EXPECT_NEAR(at(f.rgb, f, 16, 16, 0, 3) / expect, 1.0f, 0.005f) << "sigma " << sigma << " L " << depth;
    EXPECT_NEAR(at(f.transmittance, f, 16, 16) / expect, 1.0f, 0.005f);
  }
  // two overlapping boxes: z ∈ [0, 6] with σ = 0.2 and z ∈ [3, 9] with σ = 0.5, density 0.8
  RenderScene s = empty_scene(33, 33, {0.25f, 0.25f, -20.0f}, {0.25f, 0.25f, 0.0f}, 5.0f, {1, 1, 1});
  s.materials = {Material{.sigma_a = Rgb(0.2f)}, Material{.sigma_s = Rgb(0.0f), .sigma_a = Rgb(0.5f)}};
  s.volumes.push_back(medium_box({{-2, -2, 0}, {3, 3, 6}}, 0.5, 0.8, 0));
  s.volumes.push_back(medium_box({{-1.7, -1.3, 3}, {2.2, 2.4, 9}}, 0.3, 0.8, 1));
  s.geometry->commit();
  RenderStats st;
  const Film f = render_raycast(s, {.spp = 1, .aov_transmittance = true}, st);
  const float expect = std::exp(-0.8f * (0.2f * 6.0f + 0.5f * 6.0f));
  EXPECT_NEAR(at(f.transmittance, f, 16, 16) / expect, 1.0f, 0.005f);
  EXPECT_NEAR(at(f.rgb, f, 16, 16, 1, 3) / expect, 1.0f, 0.005f);
}

// A sphere of radius 1 at height 3 over the plane y = 0, the sun at 45° in the x–y plane:
// the shadow is where the ray from the ground point toward the sun meets the sphere.
TEST(Raycast, SphereShadowOnAPlaneSitsWhereGeometrySays) {
  RenderScene s = empty_scene(96, 96, {-3.0f, 12.0f, 0.01f}, {-3.0f, 0.0f, 0.0f}, 40.0f, {0, 0, 0});
  s.materials = {Material{.color = {0.5f, 0.5f, 0.5f}}, Material{.color = {0.9f, 0.1f, 0.1f}}};
  const Vec3f sun = normalize(Vec3f(1, 1, 0));
  s.lights = {Light{.kind = Light::Kind::Sun, .direction = sun, .power = {2, 2, 2}}};
  s.geometry->add_plane({0, 0, 0}, {0, 1, 0}, 0);
  const Vec3f c(0, 3, 0);
  s.geometry->add_sphere(c, 1.0f, 1);
  s.geometry->commit();
  RenderStats st;
  const Film f = render_raycast(s, {.spp = 1}, st);
  const float lit = 0.5f / float(kPi) * 2.0f * sun.y;
  int shadowed = 0, checked = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      const Vec3f d = s.camera.direction(float(x) + 0.5f, float(y) + 0.5f);
      // skip pixels that see the sphere, and the shadow's rim (within 0.05 of tangency)
      const Vec3f oc = s.camera.position - c;
      const float b = dot(oc, d), disc = b * b - (dot(oc, oc) - 1.0f);
      if (disc > -0.5f) continue;
      const Vec3f g = s.camera.position + d * (-s.camera.position.y / d.y);
      const Vec3f gc = g - c;
      const float bb = dot(gc, sun), dd = bb * bb - (dot(gc, gc) - 1.0f);
      if (std::fabs(dd) < 0.05f) continue;
      const bool in_shadow = dd > 0.0f && bb < 0.0f;
      const float v = at(f.rgb, f, x, y, 0, 3);
      ++checked;
      if (in_shadow) {
        ++shadowed;
        EXPECT_EQ(v, 0.0f) << x << "," << y;
      } else {
        EXPECT_NEAR(v, lit, 1e-4f) << x << "," << y;
      }
    }
  EXPECT_GT(shadowed, 300);
  EXPECT_GT(checked - shadowed, 1000);
}

TEST(Raycast, MirrorSphereReflectsTheSkyAndCountsDepthAsMitsuba) {
  for (int max_depth : {1, 2}) {
    RenderScene s = empty_scene(31, 31, {0, 0, -6}, {0, 0, 0}, 20.0f, {0.2f, 0.5f, 0.8f});
    s.materials = {Material{.color = {0, 0, 0}, .kd = 0.0f, .kr = 1.0f}};
    s.geometry->add_sphere({0, 0, 0}, 1.0f, 0);
    s.geometry->commit();
    RenderStats st;
    const Film f = render_raycast(s, {.spp = 1, .max_depth = max_depth}, st);
    for (int x : {15, 12, 18}) {
      const float expect = max_depth == 1 ? 0.0f : 0.5f;  // depth 1: only what the camera sees directly
      EXPECT_NEAR(at(f.rgb, f, x, 15, 1, 3), expect, 1e-5f) << "max_depth " << max_depth;
    }
    EXPECT_NEAR(at(f.rgb, f, 0, 0, 2, 3), 0.8f, 1e-6f) << "the sky itself is depth 1";
  }
}

// A solid sphere baked with smooth coverage density: the iso-surface found while marching
// lies within half a voxel of the analytic sphere, with the analytic normal.
class SolidSphere final : public model::Field {
 public:
  SolidSphere(Vec3d c, double r, double voxel) : m_c(c), m_r(r), m_v(voxel) {}
  model::BlockClass classify(const Box3d&, model::VoxelSample&) const override { return model::BlockClass::Mixed; }
  void sample_block(const model::Block& b, model::VoxelSample* out) const override {
    for (int i = 0; i < 8; ++i)
      for (int j = 0; j < 8; ++j)
        for (int k = 0; k < 8; ++k) {
          const double dist = length(b.first + Vec3d(i, j, k) * b.voxel - m_c) - m_r;
          const auto d = float(std::clamp(0.5 - dist / m_v, 0.0, 1.0));
          out[model::block_index(i, j, k)] = d > 0 ? model::VoxelSample{d, int32_t(ElementType::Rock), 0} : model::VoxelSample{};
        }
  }

 private:
  Vec3d m_c;
  double m_r, m_v;
};

TEST(Raycast, IsoSurfaceWithinHalfAVoxelOfTheBakedSphere) {
  const Vec3d c(1.3, -0.7, 2.1);
  constexpr double R = 6.0, kVoxel = 0.5;
  const SolidSphere field(c, R, kVoxel);
  const auto baked = volume::bake(field, volume::Lattice::fit({c - Vec3d(8), c + Vec3d(8)}, kVoxel), {}, {"s", {}});
  const volume::RenderVolume v(*baked);
  int hits = 0;
  for (int n = 0; n < 400; ++n) {
    // rays from a shell of radius 20 toward random points inside the sphere
    const double a = 2.399963 * n, z = 1.0 - 2.0 * (n + 0.5) / 400.0, rr = std::sqrt(1 - z * z);
    const Vec3d from = c + Vec3d(rr * std::cos(a), z, rr * std::sin(a)) * 20.0;
    const Vec3d to = c + Vec3d(std::sin(3.0 * n), std::cos(5.0 * n), std::sin(7.0 * n)) * 2.0;
    const Vec3f o(from), d(normalize(to - from));
    const volume::SurfaceCrossing hit = v.march(o, d, 0.0f, 100.0f, nullptr, {.find_surface = true});
    ASSERT_TRUE(hit.hit()) << n;
    // analytic first intersection with the sphere
    const Vec3d oc = from - c, dd(d);
    const double b = dot(oc, dd), t = -b - std::sqrt(b * b - (dot(oc, oc) - R * R));
    EXPECT_NEAR(hit.t, t, 0.5 * kVoxel) << n;
    const Vec3d p = from + dd * double(hit.t);
    EXPECT_GT(dot(Vec3d(hit.normal), normalize(p - c)), 0.96) << n;  // within 16° (a 12-voxel sphere)
    EXPECT_EQ(hit.type, int32_t(ElementType::Rock));
    ++hits;
  }
  EXPECT_EQ(hits, 400);
}

// Single scattering in a thin homogeneous slab seen straight down under a sun at zenith
// cosine μ, black sky and ground: L = σ_s·p(θ)·E·(1 − e^{−σ_t·h·(1 + 1/μ)}) / (σ_t·(1 + 1/μ)).
TEST(Raycast, SingleScatteringFromAThinSlabMatchesItsClosedForm) {
  for (const auto& [g, sigma_s, mu] : {std::tuple{0.0f, 0.05f, 1.0f}, std::tuple{0.6f, 0.08f, 0.8f}, std::tuple{-0.3f, 0.2f, 0.6f}}) {
    const float sigma_a = 0.01f, h = 4.0f;
    RenderScene s = empty_scene(21, 21, {0.0f, 30.0f, 0.0f}, {0.0f, 0.0f, 0.0001f}, 4.0f, {0, 0, 0});
    s.materials = {Material{.sigma_s = Rgb(sigma_s), .sigma_a = Rgb(sigma_a), .g = g}};
    const Vec3f sun = normalize(Vec3f(std::sqrt(1 - mu * mu), mu, 0.0f));
    s.lights = {Light{.kind = Light::Kind::Sun, .direction = sun, .power = {3, 3, 3}}};
    s.volumes.push_back(medium_box({{-20, 0, -20}, {20, h, 20}}, 0.25, 1.0, 0));
    s.geometry->commit();
    RenderStats st;
    const Film f = render_raycast(s, {.spp = 1, .light_cache_cell = 1}, st);
    const Vec3f d = s.camera.direction(10.5f, 10.5f);
    const float st_ = sigma_s + sigma_a, k = st_ * (1.0f / -d.y + 1.0f / mu);
    const float expect = sigma_s * henyey_greenstein(dot(sun, d), g) * 3.0f * (1 - std::exp(-k * h / (1.0f / -d.y))) / k * (1.0f / -d.y);
    EXPECT_NEAR(at(f.rgb, f, 10, 10, 0, 3) / expect, 1.0f, 0.01f) << "g " << g << " mu " << mu;
  }
}

TEST(Raycast, CloudDarkensTheGroundByTheShadowRayTransmittance) {
  // a white ground under a sun at zenith; a cloud box over x > 0; the camera below the cloud
  RenderScene s = empty_scene(64, 32, {0, 4, -30}, {0, 0, 0}, 30.0f, {0, 0, 0});
  s.materials = {Material{.color = {1, 1, 1}}, Material{.sigma_s = Rgb(0.1f), .sigma_a = Rgb(0.05f)}};
  s.lights = {Light{.kind = Light::Kind::Sun, .direction = {0, 1, 0}, .power = {1, 1, 1}}};
  s.geometry->add_plane({0, 0, 0}, {0, 1, 0}, 0);
  s.volumes.push_back(medium_box({{0, 10, -100}, {100, 16, 100}}, 1.0, 0.7, 1));
  s.geometry->commit();
  RenderStats st;
  const Film f = render_raycast(s, {.spp = 1}, st);
  // looking along +z, image right is −x: the cloud (x > 0) shades the left half
  const float open = at(f.rgb, f, 56, 24, 0, 3), shaded = at(f.rgb, f, 8, 24, 0, 3);
  EXPECT_NEAR(open, float(1.0 / kPi), 1e-5f);
  EXPECT_NEAR(shaded / open, std::exp(-0.15f * 0.7f * 6.0f), 0.005f);
}

TEST(Raycast, SameSeedSameImageWithOneAndTwoThreads) {
  const auto make = [] {
    RenderScene s = empty_scene(48, 32, {0, 3, -12}, {0, 1, 0}, 50.0f, {0.3f, 0.5f, 0.9f});
    s.materials = {Material{.color = {0.6f, 0.5f, 0.4f}, .ks = 0.3f}, Material{.sigma_s = Rgb(0.3f), .sigma_a = Rgb(0.02f), .g = 0.5f},
                   Material{.kd = 0.2f, .kr = 0.7f}};
    s.lights = {Light{.direction = normalize(Vec3f(0.3f, 1, -0.2f)), .power = {3, 3, 3}}};
    s.geometry->add_plane({0, 0, 0}, {0, 1, 0}, 0);
    s.geometry->add_sphere({1.5f, 1, 0}, 1.0f, 2);
    s.volumes.push_back(medium_box({{-3, 0.5, -1}, {0, 3, 2}}, 0.2, 1.0, 1));
    s.geometry->commit();
    return s;
  };
  const auto run = [&](int threads) {
    ThreadLimit limit(threads);
    RenderScene s = make();
    RenderStats st;
    return render_raycast(s, {.spp = 3, .seed = 42}, st).rgb;
  };
  const auto a = run(1), b = run(2);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(float)));
  const auto c = [&] {
    RenderScene s = make();
    RenderStats st;
    return render_raycast(s, {.spp = 3, .seed = 43}, st).rgb;
  }();
  EXPECT_NE(0, std::memcmp(a.data(), c.data(), a.size() * sizeof(float))) << "the seed drives the sampler";
}

// Windows rendered apart (here with one prepared integrator, as a render session does) hold
// exactly the whole render's pixels and AOVs: what lets tiles on a cluster assemble the image
TEST(Raycast, WindowsAssembleIntoTheWholeImageBitForBit) {
  RenderScene s = empty_scene(45, 29, {0, 3, -12}, {0, 1, 0}, 50.0f, {0.3f, 0.5f, 0.9f});
  s.materials = {Material{.color = {0.6f, 0.5f, 0.4f}, .ks = 0.3f}, Material{.sigma_s = Rgb(0.3f), .sigma_a = Rgb(0.02f), .g = 0.5f}};
  s.lights = {Light{.direction = normalize(Vec3f(0.3f, 1, -0.2f)), .power = {3, 3, 3}}};
  s.geometry->add_plane({0, 0, 0}, {0, 1, 0}, 0);
  s.volumes.push_back(medium_box({{-3, 0.5, -1}, {0, 3, 2}}, 0.2, 1.0, 1));
  s.geometry->commit();
  RenderSettings set{.integrator = "raycast", .spp = 5, .seed = 9, .aov_depth = true, .aov_transmittance = true};
  RenderStats st;
  const Film whole = render(s, set, st);
  const auto integrator = make_integrator(s, set, st);
  std::vector<float> rgb(whole.rgb.size(), -1.0f), depth(whole.depth.size(), -1.0f), trans(whole.transmittance.size(), -1.0f);
  // uneven windows, not multiples of the driver's 16-pixel tiles
  for (const auto& [xa, xb] : {std::pair{0, 13}, std::pair{13, 40}, std::pair{40, 45}})
    for (const auto& [ya, yb] : {std::pair{0, 7}, std::pair{7, 29}}) {
      set.window = {xa, ya, xb, yb};
      const Film w = render(s, *integrator, set, st);
      ASSERT_EQ(w.width, xb - xa);
      ASSERT_EQ(w.height, yb - ya);
      EXPECT_EQ(w.x0, xa);
      EXPECT_EQ(w.y0, ya);
      for (int y = 0; y < w.height; ++y)
        for (int x = 0; x < w.width; ++x) {
          const size_t i = size_t(ya + y) * 45 + size_t(xa + x), j = size_t(y) * size_t(w.width) + size_t(x);
          for (int c = 0; c < 3; ++c) rgb[3 * i + size_t(c)] = w.rgb[3 * j + size_t(c)];
          depth[i] = w.depth[j];
          trans[i] = w.transmittance[j];
        }
    }
  EXPECT_EQ(0, std::memcmp(rgb.data(), whole.rgb.data(), rgb.size() * sizeof(float)));
  EXPECT_EQ(0, std::memcmp(depth.data(), whole.depth.data(), depth.size() * sizeof(float)));
  EXPECT_EQ(0, std::memcmp(trans.data(), whole.transmittance.data(), trans.size() * sizeof(float)));
  // a window reaching past the image is refused, naming the image's size
  set.window = {40, 0, 46, 29};
  try {
    render(s, *integrator, set, st);
    ADD_FAILURE() << "a window past the image must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("45 × 29"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wg::render

namespace wg::render {
namespace {

TEST(Raycast, PointLightOnADiffusePlaneFollowsInverseSquare) {
  RenderScene s = empty_scene(41, 41, {0, 10, -0.001f}, {0, 0, 0}, 60.0f, {0, 0, 0});
  s.materials = {Material{.color = {0.6f, 0.6f, 0.6f}}};
  const Vec3f lp(1.0f, 3.0f, 2.0f);
  s.lights = {Light{.kind = Light::Kind::Point, .position = lp, .power = {50, 50, 50}}};
  s.geometry->add_plane({0, 0, 0}, {0, 1, 0}, 0);
  s.geometry->commit();
  RenderStats st;
  const Film f = render_raycast(s, {.spp = 1}, st);
  for (auto [x, y] : {std::pair{20, 20}, std::pair{5, 30}, std::pair{33, 8}}) {
    const Vec3f d = s.camera.direction(float(x) + 0.5f, float(y) + 0.5f);
    const Vec3f p = s.camera.position + d * (-s.camera.position.y / d.y);
    const Vec3f l = lp - p;
    const float r2 = dot(l, l), cos_t = l.y / std::sqrt(r2);
    EXPECT_NEAR(at(f.rgb, f, x, y, 0, 3), 0.6f / float(kPi) * 50.0f / r2 * cos_t, 2e-4f) << x << "," << y;
  }
}

TEST(Raycast, TransmissionThroughAGlassSphereOfIndexOneSeesTheSky) {
  // ior 1: the two transmission events leave the ray straight; depth 3 reaches the sky
  for (int max_depth : {2, 3}) {
    RenderScene s = empty_scene(21, 21, {0, 0, -5}, {0, 0, 0}, 20.0f, {0.3f, 0.6f, 0.9f});
    s.materials = {Material{.kd = 0.0f, .kt = 1.0f, .ior = 1.0f}};
    s.geometry->add_sphere({0, 0, 0}, 1.0f, 0);
    s.geometry->commit();
    RenderStats st;
    const Film f = render_raycast(s, {.spp = 1, .max_depth = max_depth}, st);
    EXPECT_NEAR(at(f.rgb, f, 10, 10, 2, 3), max_depth == 3 ? 0.9f : 0.0f, 1e-5f) << "max_depth " << max_depth;
  }
}

}  // namespace
}  // namespace wg::render
