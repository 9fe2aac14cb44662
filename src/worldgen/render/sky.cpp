#include <worldgen/render/sky.h>

#include <cmath>

namespace wg::render {

namespace {
constexpr size_t kNu = 128, kNv = 64;

Vec3f direction_of(float u, float v) {
  const float y = 1.0f - 2.0f * v, r = std::sqrt(std::max(0.0f, 1.0f - y * y)), phi = 2.0f * kPiF * u;
  return {r * std::cos(phi), y, r * std::sin(phi)};
}
void uv_of(const Vec3f& d, float& u, float& v) {
  float phi = std::atan2(d.z, d.x);
  if (phi < 0.0f) phi += 2.0f * kPiF;
  u = std::min(phi * (0.5f * kInvPiF), std::nextafter(1.0f, 0.0f));
  v = std::clamp((1.0f - d.y) * 0.5f, 0.0f, std::nextafter(1.0f, 0.0f));
}
}  // namespace

Sky::Sky(const Rgb& zenith, const Rgb& horizon) : m_zenith(zenith), m_horizon(horizon) {
  m_black = is_black(zenith) && is_black(horizon);
  m_uniform = zenith == horizon;
  tabulate();
}

Sky::Sky(const PhysicalSky& p) : m_physical(true) {
  m_sun_dir = normalize(p.sun_direction);
  const float elevation = std::asin(std::clamp(m_sun_dir.y, -1.0f, 1.0f));
  m_model.emplace(p.turbidity, p.ground_albedo, std::max(elevation, 0.0f));
  // below the horizon the model does not hold: its elevation-0 sky, fading through twilight
  const float dim = elevation >= 0.0f ? 1.0f : std::exp(elevation / (2.0f * kPiF / 180.0f));
  m_sky_scale = p.sky_scale * dim;
  m_sun_visible = elevation > 0.0f && p.sun_scale > 0.0f;
  if (m_sun_visible) {
    m_sun_irradiance = HosekWilkie::sun_irradiance(p.turbidity, elevation) * p.sun_scale;
    m_sun_disc = m_sun_irradiance / float(HosekWilkie::sun_solid_angle());
    m_sun_cos = float(std::cos(0.5 * HosekWilkie::kSunDiameterDeg * M_PI / 180.0));
  }
  // the ground below the horizon: E_sky on a horizontal plane (a 64 × 16 quadrature of the
  // upper hemisphere in equal-area bands) plus the sun's, reflected by a Lambertian albedo
  Rgb e_sky;
  constexpr int kPhi = 64, kBands = 16;
  for (int j = 0; j < kBands; ++j)
    for (int i = 0; i < kPhi; ++i) {
      // cosine-weighted: cos θ = sqrt(u) gives E = π · mean(L)
      const float u = (float(j) + 0.5f) / kBands, ph = 2.0f * kPiF * (float(i) + 0.5f) / kPhi;
      const float c = std::sqrt(u), s = std::sqrt(1.0f - u);
      e_sky += physical_radiance(Vec3f(s * std::cos(ph), c, s * std::sin(ph)));
    }
  e_sky = e_sky * (kPiF / float(kPhi * kBands));
  m_ground = p.ground_albedo * kInvPiF * (e_sky + m_sun_irradiance * std::max(m_sun_dir.y, 0.0f));
  m_zenith = physical_radiance(Vec3f(0, 1, 0));
  m_horizon = m_ground;
  m_black = p.sky_scale <= 0.0f;
  m_uniform = false;
  tabulate();
}

Rgb Sky::physical_radiance(const Vec3f& d) const {
  if (d.y < 0.0f) return m_ground;
  const float cos_gamma = std::clamp(dot(d, m_sun_dir), -1.0f, 1.0f);
  return m_model->radiance(d.y, std::acos(cos_gamma), cos_gamma) * m_sky_scale;
}

void Sky::tabulate() {
  // the mean luminance of each bin (4 × 4 points) for importance sampling; the bins are of
  // equal solid angle, so their mean is the sphere's
  std::vector<float> w(kNu * kNv);
  Rgb total;
  for (size_t j = 0; j < kNv; ++j)
    for (size_t i = 0; i < kNu; ++i) {
      Rgb sum;
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b)
          sum += radiance(direction_of((float(i) + (float(a) + 0.5f) / 4.0f) / float(kNu), (float(j) + (float(b) + 0.5f) / 4.0f) / float(kNv)));
      w[j * kNu + i] = luminance(sum) / 16.0f;
      total += sum;
    }
  m_mean = total / float(kNu * kNv * 16);
  m_dist = Distribution2D(w, kNu, kNv);
}

Rgb Sky::sample(float u1, float u2, Vec3f& d, float& pdf) const {
  if (m_uniform) {
    d = sample_uniform_sphere(u1, u2);
    pdf = kInv4PiF;
    return m_zenith;
  }
  float u, v, puv;
  m_dist.sample(u1, u2, u, v, puv);
  d = direction_of(u, v);
  // the pdf of the bin d maps back to: on a bin's edge, round-off may move d into the next
  // one, and MIS needs sample() and pdf() to agree exactly
  pdf = this->pdf(d);
  return radiance(d);
}

float Sky::pdf(const Vec3f& d) const {
  if (m_uniform) return kInv4PiF;
  float u, v;
  uv_of(d, u, v);
  return m_dist.pdf(u, v) * kInv4PiF;
}

}  // namespace wg::render
