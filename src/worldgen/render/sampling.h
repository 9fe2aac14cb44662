// Sampling warps and tabulated distributions shared by the integrators (pbrt-v4's
// `util/sampling.h`, Mitsuba's `warp`): each warp comes with its pdf, in solid angle.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <worldgen/core/math.h>

namespace wg::render {

inline constexpr float kPiF = float(kPi);
inline constexpr float kInvPiF = float(1.0 / kPi);
inline constexpr float kInv4PiF = float(0.25 / kPi);

/// @brief An orthonormal frame around unit `n` (Duff et al. 2017): to_world maps local
/// (x, y, z) to x·s + y·t + z·n.
struct Frame {
  Vec3f s, t, n;
  explicit Frame(const Vec3f& normal) : n(normal) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z), b = n.x * n.y * a;
    s = {1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x};
    t = {b, sign + n.y * n.y * a, -n.y};
  }
  Vec3f to_world(const Vec3f& v) const { return s * v.x + t * v.y + n * v.z; }
  Vec3f to_local(const Vec3f& v) const { return {dot(v, s), dot(v, t), dot(v, n)}; }
};

/// @brief Uniform direction on the unit sphere; pdf 1/(4π).
inline Vec3f sample_uniform_sphere(float u1, float u2) {
  const float z = 1.0f - 2.0f * u1, r = std::sqrt(std::max(0.0f, 1.0f - z * z)), phi = 2.0f * kPiF * u2;
  return {r * std::cos(phi), r * std::sin(phi), z};
}

/// @brief Cosine-weighted direction about +z (Malley: concentric disk lifted); pdf cos θ/π.
inline Vec3f sample_cosine_hemisphere(float u1, float u2) {
  // Shirley–Chiu concentric mapping of the square onto the disk
  const float a = 2.0f * u1 - 1.0f, b = 2.0f * u2 - 1.0f;
  float r = 0.0f, phi = 0.0f;
  if (a != 0.0f || b != 0.0f) {
    if (std::fabs(a) > std::fabs(b)) {
      r = a;
      phi = (kPiF / 4.0f) * (b / a);
    } else {
      r = b;
      phi = kPiF / 2.0f - (kPiF / 4.0f) * (a / b);
    }
  }
  const float x = r * std::cos(phi), y = r * std::sin(phi);
  return {x, y, std::sqrt(std::max(0.0f, 1.0f - x * x - y * y))};
}

/// @brief ln x for x > 0 finite, to about 2e-7 relative (free-flight sampling's inner loop:
/// libm's log1pf was a sixth of a volumetric render). x = m·2^e with m in [√½, √2);
/// ln m = 2·atanh(t), t = (m − 1)/(m + 1), |t| < 0.172, by its series to t⁹.
inline float fast_log(float x) {
  uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  int e = int((bits >> 23) & 0xffu) - 127;
  bits = (bits & 0x007fffffu) | 0x3f800000u;  // m in [1, 2)
  float m;
  std::memcpy(&m, &bits, sizeof m);
  if (m > 1.41421356f) {
    m *= 0.5f;
    ++e;
  }
  const float t = (m - 1.0f) / (m + 1.0f), t2 = t * t;
  const float series = t * (2.0f + t2 * (0.666666667f + t2 * (0.4f + t2 * (0.285714286f + t2 * 0.222222222f))));
  return float(e) * 0.693147181f + series;
}

/// @brief A free-flight distance with rate sigma from u ∈ [0, 1): −ln(1 − u)/sigma.
inline float sample_exponential(float u, float sigma) { return -fast_log(1.0f - u) / sigma; }

/// @brief The power heuristic (β = 2) weight of a technique with pdf `a` against one with `b`.
inline float power_heuristic(float a, float b) {
  const float a2 = a * a, b2 = b * b;
  return a2 + b2 > 0.0f ? a2 / (a2 + b2) : 0.0f;
}

/// @brief A piecewise-constant 1D distribution over [0, 1) (pbrt's PiecewiseConstant1D).
class Distribution1D {
 public:
  Distribution1D() = default;
  /// @brief From non-negative weights, one per equal-width bin; all zero → uniform.
  explicit Distribution1D(const std::vector<float>& weights);
  size_t size() const { return m_func.size(); }
  float integral() const { return m_integral; }
  /// @brief Continuous sample in [0, 1); `pdf` is the density there, `bin` the bin index.
  float sample(float u, float& pdf, size_t& bin) const;
  /// @brief Density at x in [0, 1).
  float pdf(float x) const;
  float bin_pdf(size_t bin) const { return m_integral > 0.0f ? m_func[bin] / m_integral : 1.0f; }

 private:
  std::vector<float> m_func, m_cdf;
  float m_integral = 0.0f;
};

/// @brief A piecewise-constant 2D distribution over [0, 1)² (marginal in v, conditionals in u).
class Distribution2D {
 public:
  Distribution2D() = default;
  /// @brief `weights[v·nu + u]`, nu × nv bins.
  Distribution2D(const std::vector<float>& weights, size_t nu, size_t nv);
  bool empty() const { return m_conditional.empty(); }
  /// @brief Sample (u, v) ∈ [0,1)² with density `pdf` with respect to du dv.
  void sample(float u1, float u2, float& u, float& v, float& pdf) const;
  float pdf(float u, float v) const;

 private:
  std::vector<Distribution1D> m_conditional;
  Distribution1D m_marginal;
};

}  // namespace wg::render
