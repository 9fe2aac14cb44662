// The Hosek–Wilkie sky and sun against Mitsuba 3's `sunsky` emitter (SPEC.md §6b): the
// reference radiances come from Mitsuba (tests/mitsuba/sunsky_reference.py wrote them), and
// the model must equal them within 1 %.
#include <worldgen/render/hosek_wilkie.h>

#include <gtest/gtest.h>

#include <cmath>

#include <worldgen/render/hosek_wilkie_reference.h>

namespace wg::render {
namespace {

Vec3d z_up(double el_deg, double az_deg) {
  const double el = el_deg * M_PI / 180.0, az = az_deg * M_PI / 180.0;
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}

TEST(HosekWilkie, SkyEqualsMitsubaSunskyWithinOnePercent) {
  int checked = 0;
  double worst = 0;
  for (const SkyCase& c : kSkyCases) {
    const HosekWilkie sky(c.turbidity, Rgb(c.albedo), float(double(c.sun_el) * M_PI / 180.0));
    const Vec3d s = z_up(c.sun_el, 0.0), v = z_up(c.view_el, c.view_az);
    const float gamma = float(std::acos(std::clamp(dot(s, v), -1.0, 1.0)));
    const Rgb ours = sky.radiance(float(v.z), gamma);
    for (int ch = 0; ch < 3; ++ch) {
      const double ref = c.rgb[ch];
      ASSERT_GT(ref, 0.0);
      const double rel = std::abs(double(ours[ch]) - ref) / ref;
      worst = std::max(worst, rel);
      EXPECT_LT(rel, 0.01) << "T " << c.turbidity << " albedo " << c.albedo << " sun " << c.sun_el << "° view " << c.view_el
                           << "°/" << c.view_az << "° channel " << ch << ": ours " << ours[ch] << ", Mitsuba " << ref;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 3 * int(std::size(kSkyCases)));
  RecordProperty("worst_relative_error", std::to_string(worst));
}

TEST(HosekWilkie, SunIrradianceEqualsMitsubaSunskyWithinOnePercent) {
  for (const SunCase& c : kSunCases) {
    const Rgb ours = HosekWilkie::sun_irradiance(c.turbidity, float(double(c.sun_el) * M_PI / 180.0));
    const double peak = std::max({c.rgb[0], c.rgb[1], c.rgb[2]});
    for (int ch = 0; ch < 3; ++ch) {
      // 1 %, plus 0.02 % of the brightest channel for a red sun's blue (which Mitsuba's
      // spectral-to-RGB conversion even makes slightly negative), and 1e-6 absolute for a sun
      // a million times dimmer than at noon (turbidity 10 at 1°, where the disc's integral is
      // as steep as it gets)
      const double ref = std::max(double(c.rgb[ch]), 0.0);
      const double tol = 0.01 * ref + 2e-4 * peak + 1e-6;
      EXPECT_NEAR(ours[ch], ref, tol) << "T " << c.turbidity << " sun " << c.sun_el << "° channel " << ch;
    }
  }
}

TEST(HosekWilkie, SunReddensAsItSets) {
  // the published behaviour, not a value: the red/blue ratio grows as the sun goes down
  float prev = 0;
  for (float el : {80.0f, 40.0f, 15.0f, 5.0f, 2.0f}) {
    const Rgb e = HosekWilkie::sun_irradiance(3.0f, el * float(M_PI) / 180.0f);
    const float ratio = e.x / std::max(e.z, 1e-12f);
    EXPECT_GT(ratio, prev) << el;
    prev = ratio;
  }
}

TEST(HosekWilkie, DiscSolidAngleIsTheClosedForm) {
  // 2π(1 − cos(0.2679°)) ≈ π (0.2679° in radians)² = 6.868e-5 sr
  EXPECT_NEAR(HosekWilkie::sun_solid_angle(), 2.0 * M_PI * (1.0 - std::cos(0.2679 * M_PI / 180.0)), 1e-9);
  EXPECT_NEAR(HosekWilkie::sun_solid_angle(), M_PI * std::pow(0.2679 * M_PI / 180.0, 2), 1e-9);
}

}  // namespace
}  // namespace wg::render
