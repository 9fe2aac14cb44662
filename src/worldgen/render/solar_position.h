// The sun's position in the sky from a place and a civil time (SPEC.md §6b: the sun that lights
// the atmosphere): the NOAA Solar Calculator's equations after Meeus, "Astronomical
// Algorithms" (1991), accurate to about a minute of arc for 1800–2100, with NOAA's
// atmospheric refraction correction; and the unit vector toward the sun in the scene frame.
#pragma once

#include <worldgen/core/math.h>

namespace wg::render {

/// @brief A civil date and local clock time. Fields past their usual range carry over
/// (hour = 25 is 01:00 the next day); the calendar is proleptic Gregorian.
struct SolarTime {
  int year = 2000, month = 1, day = 1;  ///< calendar date of the local clock
  double hour = 12.0, minute = 0.0, second = 0.0;  ///< local clock time
  double utc_offset_hours = 0.0;  ///< local time minus UTC, hours (UTC−7 is −7)
};

/// @brief Where the sun is seen from the ground.
struct SunAngles {
  double elevation_deg = 0.0;  ///< above the horizon, degrees, −90..90; includes refraction if asked
  double azimuth_deg = 0.0;    ///< clockwise from north (east = 90), degrees, [0, 360)
};

/// @brief Sun elevation and azimuth at latitude / longitude (degrees, north and east
/// positive) and a local time. `refraction` adds NOAA's atmospheric refraction to the
/// elevation (about 0.5° at the horizon, none above 85°). Below the horizon the elevation is
/// negative, never NaN; at the poles the azimuth stays defined. Cost: a few dozen
/// trigonometric calls.
SunAngles solar_position(double latitude_deg, double longitude_deg, const SolarTime& time,
                         bool refraction = true);

/// @brief Unit vector toward the sun in the scene frame (x east, y up, −z north):
/// (sin az · cos el, sin el, −cos az · cos el).
Vec3f sun_direction(const SunAngles& sun);

/// @brief Julian day (days since −4712-01-01 12:00 UT) of a local time (Meeus ch. 7).
double julian_day(const SolarTime& time);

}  // namespace wg::render
