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
  // tabulate the mean luminance of each bin (4 × 4 points) for importance sampling
  std::vector<float> w(kNu * kNv);
  for (size_t j = 0; j < kNv; ++j)
    for (size_t i = 0; i < kNu; ++i) {
      float sum = 0.0f;
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b)
          sum += luminance(radiance(direction_of((float(i) + (float(a) + 0.5f) / 4.0f) / float(kNu),
                                                 (float(j) + (float(b) + 0.5f) / 4.0f) / float(kNv))));
      w[j * kNu + i] = sum / 16.0f;
    }
  m_dist = Distribution2D(w, kNu, kNv);
}

Rgb Sky::radiance(const Vec3f& d) const {
  const float t = std::sqrt(std::clamp(d.y, 0.0f, 1.0f));
  return m_horizon * (1.0f - t) + m_zenith * t;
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
