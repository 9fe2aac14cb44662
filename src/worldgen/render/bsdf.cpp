#include <worldgen/render/bsdf.h>

#include <cmath>

namespace wg::render {

float fresnel_dielectric(float cos_i, float eta) {
  cos_i = std::clamp(cos_i, 0.0f, 1.0f);
  const float sin2_t = (1.0f - cos_i * cos_i) / (eta * eta);
  if (sin2_t >= 1.0f) return 1.0f;
  const float cos_t = std::sqrt(1.0f - sin2_t);
  const float r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
  const float r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
  return 0.5f * (r_parl * r_parl + r_perp * r_perp);
}

bool refract(const Vec3f& wo, const Vec3f& nf, float eta, Vec3f& wt) {
  const float cos_i = dot(wo, nf);
  const float sin2_t = std::max(0.0f, 1.0f - cos_i * cos_i) / (eta * eta);
  if (sin2_t >= 1.0f) return false;
  const float cos_t = std::sqrt(1.0f - sin2_t);
  wt = normalize(-wo / eta + nf * (cos_i / eta - cos_t));
  return true;
}

Bsdf::Bsdf(const Material& m, const Vec3f& n, const Vec3f& wo) : m_m(m), m_wo(wo) {
  m_entering = dot(wo, n) >= 0.0f;
  m_nf = m_entering ? n : -n;
  m_cos_o = std::max(dot(wo, m_nf), 0.0f);
  m_r = reflect(wo, m_nf);
  m_eta = m_entering ? m.ior : 1.0f / m.ior;
  m_wd = m.kd * max_channel(m.color);
  m_ws = m.ks;
  m_wr = m.kr;
  m_wt = m.kt;
  m_w = m_wd + m_ws + m_wr + m_wt;
}

float Bsdf::phong(const Vec3f& wi) const {
  const float c = dot(wi, m_r);
  return c > 0.0f ? std::pow(c, m_m.shininess) : 0.0f;
}

Rgb Bsdf::eval(const Vec3f& wi) const {
  const float cos_i = dot(wi, m_nf);
  if (cos_i <= 0.0f || m_cos_o <= 0.0f) return {};
  Rgb f = m_m.color * (m_m.kd * kInvPiF);
  if (m_m.ks > 0.0f) f += Rgb(m_m.ks * (m_m.shininess + 2.0f) * (0.5f * kInvPiF) * phong(wi));
  return f * cos_i;
}

float Bsdf::pdf(const Vec3f& wi) const {
  if (m_w <= 0.0f || m_wd + m_ws <= 0.0f) return 0.0f;
  const float cos_i = dot(wi, m_nf);
  if (cos_i <= 0.0f || m_cos_o <= 0.0f) return 0.0f;
  float p = 0.0f;
  if (m_wd > 0.0f) p += m_wd * cos_i * kInvPiF;
  if (m_ws > 0.0f) p += m_ws * (m_m.shininess + 1.0f) * (0.5f * kInvPiF) * phong(wi);
  return p / m_w;
}

bool Bsdf::sample(float u_lobe, float u1, float u2, BsdfSample& out) const {
  if (m_w <= 0.0f) return false;
  float x = u_lobe * m_w;
  if (x < m_wd + m_ws) {
    // a non-delta lobe: draw from the chosen one, weight by the mixture of both
    if (m_cos_o <= 0.0f) return false;
    if (x < m_wd) {
      out.wi = Frame(m_nf).to_world(sample_cosine_hemisphere(u1, u2));
    } else {
      const float c = std::pow(u1, 1.0f / (m_m.shininess + 1.0f)), s = std::sqrt(std::max(0.0f, 1.0f - c * c));
      const float phi = 2.0f * kPiF * u2;
      out.wi = normalize(Frame(m_r).to_world({s * std::cos(phi), s * std::sin(phi), c}));
    }
    out.pdf = pdf(out.wi);
    if (out.pdf <= 0.0f) return false;
    out.weight = eval(out.wi) / out.pdf;
    out.delta = out.transmission = false;
    return true;
  }
  x -= m_wd + m_ws;
  out.delta = true;
  if (x < m_wr) {
    out.wi = m_r;
    out.pdf = m_wr / m_w;
    out.weight = Rgb(m_wr / out.pdf);
    out.transmission = false;
    return true;
  }
  // smooth dielectric: reflect with probability F, refract with 1 − F
  const float F = fresnel_dielectric(m_cos_o, m_eta);
  const float u = (x - m_wr) / m_wt;  // reuse the lobe variable, uniform in [0, 1)
  if (u < F) {
    out.wi = m_r;
    out.pdf = (m_wt / m_w) * F;
    out.weight = Rgb(m_wt / (m_wt / m_w));
    out.transmission = false;
    return true;
  }
  if (!refract(m_wo, m_nf, m_eta, out.wi)) return false;  // F = 1 covers TIR; guard round-off
  out.pdf = (m_wt / m_w) * (1.0f - F);
  out.weight = Rgb(m_wt / (m_wt / m_w) / (m_eta * m_eta));
  out.transmission = true;
  return true;
}

void Bsdf::specular_lobes(Vec3f& reflect_dir, Rgb& reflect_weight, Vec3f& refract_dir, Rgb& refract_weight) const {
  reflect_dir = m_r;
  refract_weight = {};
  float kr = m_m.kr;
  if (m_m.kt > 0.0f) {
    const float F = fresnel_dielectric(m_cos_o, m_eta);
    kr += m_m.kt * F;
    if (F < 1.0f && refract(m_wo, m_nf, m_eta, refract_dir)) refract_weight = Rgb(m_m.kt * (1.0f - F) / (m_eta * m_eta));
  }
  reflect_weight = Rgb(kr);
}

}  // namespace wg::render
