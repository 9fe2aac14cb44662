// Display mapping (SPEC.md §6b): the ACES fit against its closed form written here from
// Narkowicz's published constants (a = 2.51, b = 0.03, c = 2.43, d = 0.59, e = 0.14), its
// shape (f(0) = 0, monotone, saturating at 1 past the root of (a − c)x² + (b − d)x − e = 0);
// exposure 2^ev; auto exposure of a constant image equal to log2(0.18 / L), unmoved by one
// very bright pixel in 10,000 and by non-finite pixels.
#include <worldgen/render/tonemap.h>

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

namespace wg::render {
namespace {

double aces_closed_form(double x) {
  const double a = 2.51, b = 0.03, c = 2.43, d = 0.59, e = 0.14;
  return x * (a * x + b) / (x * (c * x + d) + e);
}

std::vector<float> constant_image(std::size_t pixels, float r, float g, float b) {
  std::vector<float> img(3 * pixels);
  for (std::size_t i = 0; i < pixels; ++i) {
    img[3 * i] = r;
    img[3 * i + 1] = g;
    img[3 * i + 2] = b;
  }
  return img;
}

TEST(Tonemap, ExposureScaleIsPowerOfTwo) {
  EXPECT_FLOAT_EQ(exposure_scale(0.0f), 1.0f);
  EXPECT_FLOAT_EQ(exposure_scale(1.0f), 2.0f);
  EXPECT_FLOAT_EQ(exposure_scale(-3.0f), 0.125f);
  EXPECT_NEAR(exposure_scale(0.5f), std::sqrt(2.0f), 1e-6f);
}

TEST(Tonemap, AcesMatchesClosedForm) {
  for (const double x : {0.01, 0.05, 0.18, 0.5, 1.0, 2.0, 4.0, 7.0}) {
    const double expect = std::min(1.0, aces_closed_form(x));
    EXPECT_NEAR(static_cast<double>(aces_filmic(static_cast<float>(x))), expect, 1e-6) << x;
  }
  EXPECT_EQ(aces_filmic(0.0f), 0.0f);
  // by hand: f(1) = 2.54 / 3.16
  EXPECT_NEAR(aces_filmic(1.0f), 2.54f / 3.16f, 1e-6f);
}

TEST(Tonemap, AcesIsMonotoneAndSaturates) {
  float prev = 0.0f;
  for (int i = 1; i <= 20000; ++i) {
    const float x = 0.001f * static_cast<float>(i);  // 0.001 .. 20
    const float y = aces_filmic(x);
    EXPECT_GE(y, prev) << x;
    EXPECT_LE(y, 1.0f) << x;
    prev = y;
  }
  // f reaches 1 where 0.08x² − 0.56x − 0.14 = 0
  const double root = (0.56 + std::sqrt(0.56 * 0.56 + 4.0 * 0.08 * 0.14)) / (2.0 * 0.08);
  EXPECT_LT(aces_filmic(static_cast<float>(root * 0.99)), 1.0f);
  EXPECT_EQ(aces_filmic(static_cast<float>(root * 1.01)), 1.0f);
  EXPECT_EQ(aces_filmic(1e4f), 1.0f);
  EXPECT_EQ(aces_filmic(std::numeric_limits<float>::infinity()), 1.0f);
  EXPECT_EQ(aces_filmic(-1.0f), 0.0f);
  EXPECT_EQ(aces_filmic(std::numeric_limits<float>::quiet_NaN()), 0.0f);
}

TEST(Tonemap, ToneMapAppliesScaleThenCurve) {
  std::vector<float> img = {0.25f, 0.5f, 1.0f, 2.0f, 0.0f, 3.0f};
  std::vector<float> lin = img;
  tone_map(img.data(), 2, 2.0f, ToneCurve::Aces);
  tone_map(lin.data(), 2, 2.0f, ToneCurve::None);
  const double src[] = {0.25, 0.5, 1.0, 2.0, 0.0, 3.0};
  for (int i = 0; i < 6; ++i) {
    EXPECT_FLOAT_EQ(lin[i], static_cast<float>(2.0 * src[i]));
    EXPECT_NEAR(static_cast<double>(img[i]), std::min(1.0, aces_closed_form(2.0 * src[i])), 1e-6);
  }
}

TEST(Tonemap, AutoExposureOfConstantImage) {
  for (const float l : {0.01f, 0.18f, 0.5f, 3.0f, 200.0f}) {
    const std::vector<float> img = constant_image(1000, l, l, l);  // grey: luminance = l
    EXPECT_NEAR(auto_exposure_ev(img.data(), 1000), std::log2(0.18 / static_cast<double>(l)), 1e-4) << l;
  }
  // a coloured image: L = 0.2126·1 + 0.7152·0.5 + 0.0722·0.25
  const double l = 0.2126 + 0.7152 * 0.5 + 0.0722 * 0.25;
  const std::vector<float> img = constant_image(500, 1.0f, 0.5f, 0.25f);
  EXPECT_NEAR(auto_exposure_ev(img.data(), 500), std::log2(0.18 / l), 1e-4);
}

TEST(Tonemap, AutoExposureOfBlackImageIsZero) {
  const std::vector<float> img = constant_image(100, 0.0f, 0.0f, 0.0f);
  EXPECT_EQ(auto_exposure_ev(img.data(), 100), 0.0f);
  EXPECT_EQ(auto_exposure_ev(img.data(), 0), 0.0f);
}

TEST(Tonemap, OneBrightPixelDoesNotSetTheExposure) {
  std::vector<float> img = constant_image(10000, 0.3f, 0.3f, 0.3f);
  const float base = auto_exposure_ev(img.data(), 10000);
  img[3 * 4321] = img[3 * 4321 + 1] = img[3 * 4321 + 2] = 1e6f;  // a sun disc
  EXPECT_NEAR(auto_exposure_ev(img.data(), 10000), base, 0.01f);
  // on a textured image too: half at 0.1, half at 0.4 (log average 0.2)
  for (std::size_t i = 0; i < 10000; ++i)
    img[3 * i] = img[3 * i + 1] = img[3 * i + 2] = i % 2 ? 0.1f : 0.4f;
  const float textured = auto_exposure_ev(img.data(), 10000);
  img[3 * 7] = img[3 * 7 + 1] = img[3 * 7 + 2] = 1e6f;
  EXPECT_NEAR(auto_exposure_ev(img.data(), 10000), textured, 0.01f);
}

TEST(Tonemap, AutoExposureIgnoresNonFinitePixels) {
  std::vector<float> img = constant_image(1000, 0.5f, 0.5f, 0.5f);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  img[0] = nan;
  img[3 * 10 + 1] = inf;
  img[3 * 20 + 2] = -inf;
  const float ev = auto_exposure_ev(img.data(), 1000);
  ASSERT_TRUE(std::isfinite(ev));
  EXPECT_NEAR(ev, std::log2(0.18 / 0.5), 1e-4);
  // an image of nothing but NaN gives 0
  const std::vector<float> bad = constant_image(10, nan, nan, nan);
  EXPECT_EQ(auto_exposure_ev(bad.data(), 10), 0.0f);
}

}  // namespace
}  // namespace wg::render
