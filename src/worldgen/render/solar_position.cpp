// NOAA's solar position equations (SPEC.md §6b), step for step as the NOAA Solar Calculator
// spreadsheet writes them after Meeus; only the azimuth is taken in its atan2 form (Meeus
// eq. 13.5), equal to NOAA's arccos form but defined at the poles and free of rounding past ±1.
#include <worldgen/render/solar_position.h>

#include <algorithm>
#include <cmath>

namespace wg::render {
namespace {

double sind(double deg) { return std::sin(radians(deg)); }
double cosd(double deg) { return std::cos(radians(deg)); }

/// @brief x mod m in [0, m).
double wrap(double x, double m) {
  const double r = std::fmod(x, m);
  return r < 0.0 ? r + m : r;
}

/// @brief NOAA's refraction correction in degrees for a geometric elevation in degrees.
double refraction_deg(double e) {
  if (e > 85.0) return 0.0;
  const double t = std::tan(radians(e));
  double arcsec;
  if (e > 5.0)
    arcsec = 58.1 / t - 0.07 / (t * t * t) + 0.000086 / (t * t * t * t * t);
  else if (e > -0.575)
    arcsec = 1735.0 + e * (-518.2 + e * (103.4 + e * (-12.79 + e * 0.711)));
  else
    arcsec = -20.772 / t;
  return arcsec / 3600.0;
}

}  // namespace

double julian_day(const SolarTime& t) {
  // Julian day at local midnight of the date (Meeus eq. 7.1, Gregorian calendar)
  int y = t.year, m = t.month;
  if (m <= 2) { y -= 1; m += 12; }
  const double a = std::floor(y / 100.0), b = 2.0 - a + std::floor(a / 4.0);
  const double jd0 = std::floor(365.25 * (y + 4716)) + std::floor(30.6001 * (m + 1)) + t.day + b - 1524.5;
  // add the clock time, then shift local time to UT
  const double day_fraction = (t.hour + t.minute / 60.0 + t.second / 3600.0) / 24.0;
  return jd0 + day_fraction - t.utc_offset_hours / 24.0;
}

SunAngles solar_position(double lat, double lon, const SolarTime& time, bool refraction) {
  // Julian century from J2000.0
  const double jc = (julian_day(time) - 2451545.0) / 36525.0;

  // the sun's mean orbit and the equation of centre
  const double l0 = wrap(280.46646 + jc * (36000.76983 + jc * 0.0003032), 360.0);  // mean longitude
  const double m = 357.52911 + jc * (35999.05029 - 0.0001537 * jc);               // mean anomaly
  const double e = 0.016708634 - jc * (0.000042037 + 0.0000001267 * jc);          // eccentricity
  const double c = sind(m) * (1.914602 - jc * (0.004817 + 0.000014 * jc)) +
                   sind(2.0 * m) * (0.019993 - 0.000101 * jc) + sind(3.0 * m) * 0.000289;

  // apparent longitude (nutation and aberration), corrected obliquity, declination
  const double omega = 125.04 - 1934.136 * jc;
  const double apparent_long = l0 + c - 0.00569 - 0.00478 * sind(omega);
  const double mean_obliquity =
      23.0 + (26.0 + (21.448 - jc * (46.815 + jc * (0.00059 - jc * 0.001813))) / 60.0) / 60.0;
  const double obliquity = mean_obliquity + 0.00256 * cosd(omega);
  const double decl = degrees(std::asin(std::clamp(sind(obliquity) * sind(apparent_long), -1.0, 1.0)));

  // equation of time, minutes
  const double yv = std::tan(radians(obliquity / 2.0)) * std::tan(radians(obliquity / 2.0));
  const double eot = 4.0 * degrees(yv * sind(2.0 * l0) - 2.0 * e * sind(m) +
                                   4.0 * e * yv * sind(m) * cosd(2.0 * l0) -
                                   0.5 * yv * yv * sind(4.0 * l0) - 1.25 * e * e * sind(2.0 * m));

  // true solar time (minutes, in [0, 1440)) and hour angle (degrees, negative before noon)
  const double clock_min = time.hour * 60.0 + time.minute + time.second / 60.0;
  const double tst = wrap(clock_min + eot + 4.0 * lon - 60.0 * time.utc_offset_hours, 1440.0);
  const double ha = tst / 4.0 - 180.0;

  // zenith and elevation
  const double cos_zen = std::clamp(sind(lat) * sind(decl) + cosd(lat) * cosd(decl) * cosd(ha), -1.0, 1.0);
  const double elevation = 90.0 - degrees(std::acos(cos_zen));

  // azimuth clockwise from north: Meeus' azimuth from south, turned by 180°
  const double az_south = degrees(std::atan2(sind(ha), cosd(ha) * sind(lat) - std::tan(radians(decl)) * cosd(lat)));
  SunAngles out;
  out.azimuth_deg = wrap(az_south + 180.0, 360.0);
  out.elevation_deg = refraction ? std::min(90.0, elevation + refraction_deg(elevation)) : elevation;
  return out;
}

Vec3f sun_direction(const SunAngles& sun) {
  const double el = radians(sun.elevation_deg), az = radians(sun.azimuth_deg);
  return Vec3f(static_cast<float>(std::sin(az) * std::cos(el)), static_cast<float>(std::sin(el)),
               static_cast<float>(-std::cos(az) * std::cos(el)));
}

}  // namespace wg::render
