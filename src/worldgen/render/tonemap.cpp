// Exposure and tone curves for display output (SPEC.md §6b).
#include <worldgen/render/tonemap.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace wg::render {
namespace {

constexpr float kMiddleGrey = 0.18f;
constexpr double kLogDelta = 1e-6;     // keeps ln finite on black pixels
constexpr std::size_t kDropPerMille = 10;  // the brightest 1 % is ignored

}  // namespace

float exposure_scale(float ev) { return std::exp2(ev); }

float auto_exposure_ev(const float* rgb, std::size_t pixels) {
  // luminance of each pixel with finite channels
  std::vector<float> lum;
  lum.reserve(pixels);
  for (std::size_t i = 0; i < pixels; ++i) {
    const float r = rgb[3 * i], g = rgb[3 * i + 1], b = rgb[3 * i + 2];
    if (!std::isfinite(r) || !std::isfinite(g) || !std::isfinite(b)) continue;
    const float l = 0.2126f * r + 0.7152f * g + 0.0722f * b;
    lum.push_back(std::isfinite(l) ? std::max(l, 0.0f) : 0.0f);
  }
  const std::size_t keep = lum.size() - lum.size() * kDropPerMille / 1000;
  if (keep == 0) return 0.0f;

  // the keep-th smallest luminance; the sum below runs in pixel order, so the result does not
  // depend on how nth_element arranged the copy
  std::vector<float> sorted = lum;
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(keep - 1), sorted.end());
  const float threshold = sorted[keep - 1];
  sorted = {};
  if (threshold <= 0.0f) return 0.0f;  // every kept pixel is black

  // log average over the kept pixels: everything below the threshold, then as many copies of
  // the threshold as fill `keep`
  double sum = 0.0;
  std::size_t below = 0;
  for (const float l : lum)
    if (l < threshold) {
      sum += std::log(kLogDelta + static_cast<double>(l));
      ++below;
    }
  sum += static_cast<double>(keep - below) * std::log(kLogDelta + static_cast<double>(threshold));
  const double log_average = std::exp(sum / static_cast<double>(keep)) - kLogDelta;
  if (!(log_average > 0.0)) return 0.0f;  // round-off on a nearly black image
  return static_cast<float>(std::log2(static_cast<double>(kMiddleGrey) / log_average));
}

float aces_filmic(float x) {
  if (!(x > 0.0f)) return 0.0f;   // negatives and NaN
  if (x > 1e6f) return 1.0f;      // far past saturation (the curve reaches 1 near x = 7.24)
  const float y = x * (2.51f * x + 0.03f) / (x * (2.43f * x + 0.59f) + 0.14f);
  return std::clamp(y, 0.0f, 1.0f);
}

void tone_map(float* rgb, std::size_t pixels, float scale, ToneCurve curve) {
  const std::size_t n = 3 * pixels;
  switch (curve) {
    case ToneCurve::None:
      for (std::size_t i = 0; i < n; ++i) rgb[i] *= scale;
      break;
    case ToneCurve::Aces:
      for (std::size_t i = 0; i < n; ++i) rgb[i] = aces_filmic(rgb[i] * scale);
      break;
  }
}

}  // namespace wg::render
