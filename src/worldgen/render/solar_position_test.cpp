// NOAA solar position (SPEC.md §6b) against independent values: the NREL SPA paper's worked
// example (Reda & Andreas 2004, NREL/TP-560-34302, table A5.1) and NREL SPA as implemented by
// pvlib 0.16.1 (`pvlib.solarposition.get_solarposition(..., method='nrel_numpy')`, defaults:
// 101325 Pa, 12 °C, delta_t 67 s), all within 0.1°; Julian days from Meeus' worked examples;
// refraction near sunrise; the sun below the horizon; the scene-frame sun vector.
#include <worldgen/render/solar_position.h>

#include <cmath>

#include <gtest/gtest.h>

namespace wg::render {
namespace {

constexpr double kTolDeg = 0.1;

/// @brief Smallest difference between two azimuths, degrees.
double azimuth_diff(double a, double b) {
  const double d = std::fmod(std::fabs(a - b), 360.0);
  return d > 180.0 ? 360.0 - d : d;
}

struct Reference {
  const char* name;
  double lat, lon;
  SolarTime time;
  double elevation_deg, azimuth_deg;  // apparent (refracted) elevation, azimuth from north
};

// NREL SPA via pvlib 0.16.1 (method='nrel_numpy'), apparent_elevation / azimuth.
const Reference kPvlib[] = {
    {"Sydney, summer morning", -33.8688, 151.2093, {2021, 12, 21, 9, 15, 0, 11}, 41.61864, 92.55713},
    {"Greenwich, winter afternoon", 51.4769, -0.0005, {2020, 12, 21, 14, 30, 0, 0}, 8.13589, 214.70327},
    {"Tromso, midnight sun", 69.6492, 18.9553, {2022, 6, 21, 23, 30, 0, 2}, 4.26981, 342.55519},
    {"Cape Town, winter afternoon", -33.9249, 18.4241, {2019, 6, 21, 16, 0, 0, 2}, 16.76766, 314.62337},
    {"Quito, equinox noon", -0.1807, -78.4678, {2023, 3, 20, 12, 0, 0, -5}, 84.66743, 88.84716},
    {"Tokyo, summer morning", 35.6762, 139.6503, {2024, 8, 1, 7, 0, 0, 9}, 24.83239, 85.03839},
};

TEST(SolarPosition, JulianDayMatchesMeeus) {
  // J2000.0 is JD 2451545.0; Meeus example 7.a: 1957 October 4.81 UT is JD 2436116.31;
  // Meeus ch. 7's list of checks: 1987 June 19.5, 1900 January 1.0, 1600 January 1.0.
  EXPECT_DOUBLE_EQ(julian_day({2000, 1, 1, 12, 0, 0, 0}), 2451545.0);
  EXPECT_NEAR(julian_day({1957, 10, 4, 0.81 * 24.0, 0, 0, 0}), 2436116.31, 1e-6);
  EXPECT_DOUBLE_EQ(julian_day({1987, 6, 19, 12, 0, 0, 0}), 2446966.0);
  EXPECT_DOUBLE_EQ(julian_day({1900, 1, 1, 0, 0, 0, 0}), 2415020.5);
  EXPECT_DOUBLE_EQ(julian_day({1600, 1, 1, 0, 0, 0, 0}), 2305447.5);
  // a local time at UTC−7 is seven hours later in UT
  EXPECT_NEAR(julian_day({2000, 1, 1, 5, 0, 0, -7}), 2451545.0, 1e-9);
}

TEST(SolarPosition, NrelSpaPaperExample) {
  // Reda & Andreas 2004: 2003-10-17 12:30:30 at UTC−7, 39.742476 N, 105.1786 W →
  // topocentric zenith 50.11162° (refracted at 820 mbar, 11 °C), azimuth 194.34024°.
  const SunAngles s = solar_position(39.742476, -105.1786, {2003, 10, 17, 12, 30, 30, -7});
  EXPECT_NEAR(90.0 - s.elevation_deg, 50.11162, kTolDeg);
  EXPECT_NEAR(azimuth_diff(s.azimuth_deg, 194.34024), 0.0, kTolDeg);
}

TEST(SolarPosition, MatchesNrelSpaAcrossPlacesAndSeasons) {
  for (const Reference& r : kPvlib) {
    const SunAngles s = solar_position(r.lat, r.lon, r.time);
    EXPECT_NEAR(s.elevation_deg, r.elevation_deg, kTolDeg) << r.name;
    EXPECT_NEAR(azimuth_diff(s.azimuth_deg, r.azimuth_deg), 0.0, kTolDeg) << r.name;
    EXPECT_GE(s.azimuth_deg, 0.0) << r.name;
    EXPECT_LT(s.azimuth_deg, 360.0) << r.name;
  }
}

TEST(SolarPosition, RefractionMattersAtSunrise) {
  // Greenwich 2020-12-21 08:12 UT, just after sunrise. NREL SPA via pvlib 0.16.1:
  // geometric elevation 0.21280°, apparent 0.66434°, azimuth 130.04046°.
  const SolarTime t{2020, 12, 21, 8, 12, 0, 0};
  const SunAngles apparent = solar_position(51.4769, -0.0005, t, true);
  const SunAngles geometric = solar_position(51.4769, -0.0005, t, false);
  EXPECT_NEAR(apparent.elevation_deg, 0.66434, kTolDeg);
  EXPECT_NEAR(geometric.elevation_deg, 0.21280, kTolDeg);
  EXPECT_NEAR(azimuth_diff(apparent.azimuth_deg, 130.04046), 0.0, kTolDeg);
  // refraction lifts the disc by about its own width here, and does not move it in azimuth
  EXPECT_GT(apparent.elevation_deg - geometric.elevation_deg, 0.4);
  EXPECT_DOUBLE_EQ(apparent.azimuth_deg, geometric.azimuth_deg);
  // above 85° NOAA applies no refraction at all (Quito near solar noon at the equinox)
  const SolarTime noon{2023, 3, 20, 12, 21, 0, -5};
  const SunAngles q = solar_position(-0.1807, -78.4678, noon, false);
  ASSERT_GT(q.elevation_deg, 85.0);
  EXPECT_EQ(solar_position(-0.1807, -78.4678, noon, true).elevation_deg, q.elevation_deg);
}

TEST(SolarPosition, BelowTheHorizonIsNegativeAndFinite) {
  // NREL SPA via pvlib 0.16.1, which refracts nothing this far down; NOAA's −20.772″/tan e
  // still adds 0.03° at −11.6°
  const Reference night[] = {
      {"Greenwich, winter midnight", 51.4769, -0.0005, {2020, 12, 21, 0, 0, 0, 0}, -61.95818, 0.94895},
      {"McMurdo, polar night noon", -77.846, 166.676, {2021, 6, 21, 12, 0, 0, 12}, -11.60978, 12.87324},
  };
  for (const Reference& r : night) {
    const SunAngles s = solar_position(r.lat, r.lon, r.time);
    ASSERT_TRUE(std::isfinite(s.elevation_deg) && std::isfinite(s.azimuth_deg)) << r.name;
    EXPECT_LT(s.elevation_deg, 0.0) << r.name;
    EXPECT_NEAR(s.elevation_deg, r.elevation_deg, kTolDeg) << r.name;
    EXPECT_NEAR(azimuth_diff(s.azimuth_deg, r.azimuth_deg), 0.0, kTolDeg) << r.name;
  }
  // at the poles the azimuth stays defined
  for (double lat : {90.0, -90.0}) {
    const SunAngles s = solar_position(lat, 0.0, {2021, 3, 1, 6, 0, 0, 0});
    EXPECT_TRUE(std::isfinite(s.elevation_deg) && std::isfinite(s.azimuth_deg));
  }
}

TEST(SolarPosition, ClockFieldsCarryOver) {
  // 25:00 on the 20th is 01:00 on the 21st
  const SunAngles a = solar_position(45.0, 7.0, {2022, 6, 20, 25, 0, 0, 1});
  const SunAngles b = solar_position(45.0, 7.0, {2022, 6, 21, 1, 0, 0, 1});
  EXPECT_NEAR(a.elevation_deg, b.elevation_deg, 1e-9);
  EXPECT_NEAR(azimuth_diff(a.azimuth_deg, b.azimuth_deg), 0.0, 1e-9);
}

TEST(SunDirection, SceneFrameAxes) {
  // x east, y up, −z north
  auto near = [](const Vec3f& v, const Vec3f& w) { return length(v - w) < 1e-6f; };
  EXPECT_TRUE(near(sun_direction({0.0, 0.0}), Vec3f(0, 0, -1)));    // north horizon
  EXPECT_TRUE(near(sun_direction({0.0, 90.0}), Vec3f(1, 0, 0)));    // east
  EXPECT_TRUE(near(sun_direction({0.0, 180.0}), Vec3f(0, 0, 1)));   // south
  EXPECT_TRUE(near(sun_direction({0.0, 270.0}), Vec3f(-1, 0, 0)));  // west
  EXPECT_TRUE(near(sun_direction({90.0, 123.0}), Vec3f(0, 1, 0)));  // zenith
  // elevation 30° toward the south-east: (sin 135° cos 30°, sin 30°, −cos 135° cos 30°)
  const float h = std::sqrt(3.0f) / 2.0f, s = std::sqrt(0.5f);
  const Vec3f d = sun_direction({30.0, 135.0});
  EXPECT_TRUE(near(d, Vec3f(s * h, 0.5f, s * h)));
  EXPECT_NEAR(length(d), 1.0f, 1e-6f);
}

}  // namespace
}  // namespace wg::render
