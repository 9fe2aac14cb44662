// SPEC.md §4: zero density outside [y0, y1]; the mean density per height in each outer zone
// rises from the layer's face toward the central zone as (s/ΔZ)^n.
#include <worldgen/model/cloud_layer.h>

#include <cmath>

#include <gtest/gtest.h>

#include <worldgen/core/param_error.h>

namespace wg::model {
namespace {

CloudLayerParams layer(double n_lower, double n_upper) {
  CloudLayerParams p;
  p.box = {{0, 0, 0}, {4000, 400, 4000}};
  p.y0 = 50;
  p.y1 = 350;
  p.lower = 100;
  p.upper = 120;
  p.n_lower = n_lower;
  p.n_upper = n_upper;
  p.coverage = 0.6;  // fBm + 0.6 is almost always positive: the zone factor shows cleanly
  p.fbm.frequency = 1.0 / 150.0;
  p.seed = 77;
  return p;
}

double mean_at_height(const CloudLayer& c, double y) {
  double s = 0;
  int n = 0;
  for (double x = 5; x < 4000; x += 23.0)
    for (double z = 5; z < 4000; z += 23.0, ++n) s += double(c.density({x, y, z}));
  return s / n;
}

TEST(CloudLayer, ZeroOutsideTheLayer) {
  const CloudLayer c(layer(1.0, 1.0));
  for (double y : {0.0, 20.0, 49.9, 350.1, 399.0})
    for (double x = 0; x < 4000; x += 97)
      for (double z = 0; z < 4000; z += 131) ASSERT_EQ(c.density({x, y, z}), 0.0f) << "y = " << y;
  EXPECT_GT(mean_at_height(c, 200.0), 0.1);
}

// Fit log(mean(s)) = n·log(s/ΔZ) + c on each zone; the horizontal mean over 30 000 points
// leaves about 2 % noise per height, so the fitted exponent is within ±0.12 of n.
TEST(CloudLayer, MeanDensityRisesAsTheExponentPredicts) {
  for (auto [nl, nu] : {std::pair{2.0, 0.5}, std::pair{1.0, 3.0}}) {
    const auto p = layer(nl, nu);
    const CloudLayer c(p);
    const auto fit = [&](bool lower) {
      double sx = 0, sy = 0, sxx = 0, sxy = 0;
      int n = 0;
      for (double f = 0.15; f < 0.96; f += 0.1, ++n) {
        const double dz = lower ? p.lower : p.upper;
        const double y = lower ? p.y0 + f * dz : p.y1 - f * dz;
        const double lx = std::log(f), ly = std::log(mean_at_height(c, y));
        sx += lx;
        sy += ly;
        sxx += lx * lx;
        sxy += lx * ly;
      }
      return (n * sxy - sx * sy) / (n * sxx - sx * sx);
    };
    EXPECT_NEAR(fit(true), nl, 0.12) << "lower zone";
    EXPECT_NEAR(fit(false), nu, 0.12) << "upper zone";
  }
}

TEST(CloudLayer, ZoneFactorIsZeroAtTheFacesAndOneInTheCentre) {
  const CloudLayer c(layer(2.0, 0.5));
  EXPECT_EQ(c.zone_factor(50.0), 0.0);
  EXPECT_EQ(c.zone_factor(350.0), 0.0);
  EXPECT_DOUBLE_EQ(c.zone_factor(100.0), std::pow(0.5, 2.0));
  EXPECT_DOUBLE_EQ(c.zone_factor(290.0), std::pow(0.5, 0.5));
  EXPECT_EQ(c.zone_factor(200.0), 1.0);
}

TEST(CloudLayer, ZonesMustFitTheLayer) {
  auto p = layer(1, 1);
  p.lower = 200;
  p.upper = 200;
  try {
    CloudLayer c(p);
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.field(), "upper");
  }
}

}  // namespace
}  // namespace wg::model
