#include <worldgen/sim/thermo.h>

#include <algorithm>
#include <cmath>

namespace wg::sim {

double saturation_mixing_ratio(double T, double p) {
  return 3.8 / (p * 0.01) * std::exp(17.27 * (T - 273.0) / (T - 36.0));
}

double saturation_mixing_ratio_bolton(double T, double p) {
  const double tc = T - 273.15, es = 6.112 * std::exp(17.67 * tc / (tc + 243.5)), ph = p * 0.01;
  return 0.622 * es / (ph - es);
}

namespace {
// dq_vs/dT of the Kessler form, from q_vs(T) itself (the derivative of its exponent times it)
double dqvs_dT(double T, double qvs) {
  const double d = T - 36.0;
  return qvs * 17.27 * (273.0 - 36.0) / (d * d);
}
}  // namespace

Adjusted saturation_adjustment(double T0, double qv0, double qc0, double p, const Constants& k, double qvs_T0) {
  const double lc = k.Lv / k.cp, qt = qv0 + qc0;
  // all cloud water evaporated: if that leaves the air unsaturated, it is the answer. Air
  // saturated at T0 with cloud in it stays saturated at T_dry < T0 (q_vs increases with T),
  // and where the cloud is more than 1e-12 the margin, q_c + q_vs(T0) − q_vs(T_dry), is
  // many orders above q_vs's rounding (1e-17): that answer is known without q_vs(T_dry).
  const double T_dry = T0 - lc * qc0;
  if (!(qvs_T0 >= 0.0 && qc0 > 1e-12 && qv0 >= qvs_T0)) {
    const double qvs_dry = qc0 == 0.0 && qvs_T0 >= 0.0 ? qvs_T0 : saturation_mixing_ratio(T_dry, p);
    if (qt <= qvs_dry) return {T_dry, qt, 0.0, 0, qvs_dry};
    if (qc0 == 0.0) qvs_T0 = qvs_dry;  // T_dry = T0 there
  }
  // saturated: T + lc·q_vs(T) = T0 + lc·q_v0, by Newton's method (f is increasing and convex).
  // Each step evaluates q_vs once; where the last step left T as it was (an adjusted cell
  // adjusted again), that value is the answer's q_v.
  const double h = T0 + lc * qv0;
  double T = T0, qvs = qvs_T0 >= 0.0 ? qvs_T0 : saturation_mixing_ratio(T0, p);
  int it = 0;
  for (; it < 50; ++it) {
    if (it > 0) qvs = saturation_mixing_ratio(T, p);
    const double f = T + lc * qvs - h;
    const double dT = f / (1.0 + lc * dqvs_dT(T, qvs));
    T -= dT;
    if (std::fabs(dT) < 1e-10) {
      ++it;
      if (dT != 0.0) qvs = saturation_mixing_ratio(T, p);
      return {T, qvs, qt - qvs, it, qvs};
    }
  }
  qvs = saturation_mixing_ratio(T, p);
  return {T, qvs, qt - qvs, it, qvs};
}

double kessler_rain_production(double qc, double qr) {
  return 0.001 * std::max(qc - 0.001, 0.0) + 2.2 * qc * std::pow(std::max(qr, 0.0), 0.875);
}

double rain_evaporation_rate(double rho, double qr, double qv, double qvs, double p) {
  if (qr <= 0.0 || qv >= qvs) return 0.0;
  const double r = 0.001 * rho, rqr = r * qr, ph = p * 0.01;
  const double vent = (1.6 + 124.9 * std::pow(rqr, 0.2046)) * std::pow(rqr, 0.525);
  return vent / (2.55e6 / (ph * qvs) + 5.4e5) * (qvs - qv) / (r * qvs);
}

double rain_terminal_velocity(double rho, double qr, double rho_surface) {
  if (qr <= 0.0) return 0.0;
  return 36.34 * std::pow(0.001 * rho * qr, 0.1364) * std::sqrt(rho_surface / rho);
}

double marshall_palmer_lambda(double rain_rate_mm_h) { return 4.1 * std::pow(rain_rate_mm_h, -0.21); }

double drop_fall_speed(double diameter_mm) { return 9.65 - 10.3 * std::exp(-0.6 * diameter_mm); }

}  // namespace wg::sim
