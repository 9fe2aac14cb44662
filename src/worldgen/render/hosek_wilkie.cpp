#include <worldgen/render/hosek_wilkie.h>

#include <algorithm>
#include <cmath>

namespace wg::render {

namespace hosek_wilkie {
extern const double kSkyParams[10][2][6][3][9];
extern const double kSkyRadiance[10][2][6][3];
extern const double kSunIrradiance[10][45][3][4];
}  // namespace hosek_wilkie

namespace {

constexpr double kCieYIntegral = 106.856895;          // ∫ ȳ(λ) dλ, Mitsuba's MI_CIE_Y_NORMALIZATION⁻¹
constexpr double kSunSpectralToRgb = 467.069280386;   // Mitsuba's SPEC_TO_RGB_SUN_CONV
constexpr int kSunSegments = 45;

// the two turbidity levels around t ∈ [1, 10] and the weight of the upper one
void turbidity_levels(float t, int& lo, int& hi, double& w) {
  const double x = std::clamp(double(t), 1.0, 10.0) - 1.0;
  lo = std::min(int(x), 9);
  hi = std::min(lo + 1, 9);
  w = x - double(lo);
}

}  // namespace

HosekWilkie::HosekWilkie(float turbidity, const Rgb& albedo, float sun_elevation) {
  using namespace hosek_wilkie;
  const double eta = std::clamp(double(sun_elevation), 0.0, 0.5 * M_PI);
  const double x = std::cbrt(eta / (0.5 * M_PI));
  // quintic Bézier weights of the six control points
  double b[6];
  const double binom[6] = {1, 5, 10, 10, 5, 1};
  for (int k = 0; k < 6; ++k) b[k] = binom[k] * std::pow(x, k) * std::pow(1.0 - x, 5 - k);
  int t0, t1;
  double wt;
  turbidity_levels(turbidity, t0, t1, wt);
  for (int c = 0; c < 3; ++c) {
    const double a = std::clamp(double(albedo[c]), 0.0, 1.0);
    const double wts[2][2] = {{(1 - wt) * (1 - a), (1 - wt) * a}, {wt * (1 - a), wt * a}};
    const int ts[2] = {t0, t1};
    for (int i = 0; i < 9; ++i) {
      double v = 0;
      for (int ti = 0; ti < 2; ++ti)
        for (int ai = 0; ai < 2; ++ai)
          for (int k = 0; k < 6; ++k) v += wts[ti][ai] * b[k] * kSkyParams[ts[ti]][ai][k][c][i];
      m_params[c][i] = float(v);
    }
    double r = 0;
    for (int ti = 0; ti < 2; ++ti)
      for (int ai = 0; ai < 2; ++ai)
        for (int k = 0; k < 6; ++k) r += wts[ti][ai] * b[k] * kSkyRadiance[ts[ti]][ai][k][c];
    m_radiance[c] = float(r / kCieYIntegral);
  }
}

Rgb HosekWilkie::radiance(float cos_theta, float gamma, float cos_gamma) const {
  cos_theta = std::max(cos_theta, 0.0f);
  const float cg2 = cos_gamma * cos_gamma, zenith = std::sqrt(cos_theta);
  Rgb out;
  for (int c = 0; c < 3; ++c) {
    const float* p = m_params[c];
    const float chi = (1.0f + cg2) / std::pow(1.0f + p[8] * p[8] - 2.0f * p[8] * cos_gamma, 1.5f);
    const float f = (1.0f + p[0] * std::exp(p[1] / (cos_theta + 0.01f))) *
                    (p[2] + p[3] * std::exp(p[4] * gamma) + p[5] * cg2 + p[6] * chi + p[7] * zenith);
    out[c] = std::max(f * m_radiance[c], 0.0f);
  }
  return out;
}

namespace {

// the irradiance polynomial (the disc-integrated radiance for a disc all at elevation eta)
Rgb sun_polynomial(int t0, int t1, double wt, double eta) {
  using namespace hosek_wilkie;
  if (eta < 0.0) return {};  // that part of the disc is below the horizon
  eta = std::min(eta, 0.5 * M_PI);
  // the piecewise cubic's segment: breaks at (π/2)(i/45)³
  const int pos = std::min(int(std::cbrt(eta / (0.5 * M_PI)) * kSunSegments), kSunSegments - 1);
  const double x = eta - 0.5 * M_PI * std::pow(double(pos) / kSunSegments, 3.0);
  Rgb out;
  for (int c = 0; c < 3; ++c) {
    double e0 = 0, e1 = 0;
    for (int k = 3; k >= 0; --k) {
      e0 = e0 * x + kSunIrradiance[t0][pos][c][k];
      e1 = e1 * x + kSunIrradiance[t1][pos][c][k];
    }
    out[c] = float(std::max(0.0, ((1 - wt) * e0 + wt * e1) * kSunSpectralToRgb / kCieYIntegral));
  }
  return out;
}

}  // namespace

Rgb HosekWilkie::sun_irradiance(float turbidity, float sun_elevation) {
  int t0, t1;
  double wt;
  turbidity_levels(turbidity, t0, t1, wt);
  // near the horizon the radiance changes steeply across the disc: average the polynomial over
  // the disc's rows, each at its own elevation (chord-weighted, 32-point Gauss–Chebyshev of the
  // second kind in the vertical offset)
  const double radius = 0.5 * kSunDiameterDeg * M_PI / 180.0;
  constexpr int kRows = 32;
  Rgb sum;
  double wsum = 0;
  for (int i = 1; i <= kRows; ++i) {
    const double a = double(i) * M_PI / (kRows + 1), y = std::cos(a), w = std::sin(a) * std::sin(a);
    sum += sun_polynomial(t0, t1, wt, double(sun_elevation) + radius * y) * float(w);
    wsum += w;
  }
  return sum / float(wsum);
}

double HosekWilkie::sun_solid_angle() {
  const double half = 0.5 * kSunDiameterDeg * M_PI / 180.0;
  return 2.0 * M_PI * (1.0 - std::cos(half));
}

}  // namespace wg::render
