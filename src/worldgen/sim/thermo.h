// Moist thermodynamics and warm-rain microphysics for the weather model (SPEC.md §7a, after
// Klemp & Wilhelmson 1978 as in the DCMIP-2016 Kessler routine): saturation mixing ratio,
// saturation adjustment iterated to convergence, Kessler autoconversion and accretion, rain
// evaporation, the rain's terminal velocity, and the Marshall–Palmer drop sizes and fall
// speeds of the display particles. SI units unless a function says otherwise; mixing ratios
// in kg/kg of dry air; every function is pure.
#pragma once

namespace wg::sim {

/// @brief The physical constants of SPEC §7a (a scene's `[simulation]` may change them).
struct Constants {
  double Rd = 287.0;        ///< gas constant of dry air, J/(kg K)
  double cp = 1003.0;       ///< specific heat of dry air at constant pressure, J/(kg K)
  double Lv = 2.5e6;        ///< latent heat of vaporisation, J/kg
  double p0 = 100000.0;     ///< reference pressure of θ, Pa
  double g = 9.81;          ///< gravity, m/s²
  double kappa = 0.2875;    ///< R_d / c_p of the Exner function π = (p / p₀)^κ (SPEC's and DCMIP's value)
};

/// @brief q_vs = (3.8 / p[hPa]) · exp(17.27 (T − 273) / (T − 36)), the Kessler form (SPEC §7a).
double saturation_mixing_ratio(double T, double p);

/// @brief Bolton (1980): e_s = 6.112 exp(17.67 T_c / (T_c + 243.5)) hPa, q_s = 0.622 e_s / (p − e_s).
double saturation_mixing_ratio_bolton(double T, double p);

struct Adjusted {
  double T, qv, qc;
  int iterations;
  double qvs;  // q_vs(T, p) at the answer's T (= q_v where saturated)
};

/// @brief Saturation adjustment at fixed pressure p (Pa): conserves q_v + q_c and
/// T + (L_v / c_p) q_v, condensing until q_v = q_vs(T) where supersaturated and evaporating
/// cloud water where subsaturated (never more than there is). Newton's method on
/// f(T) = T − T₀ − (L_v / c_p)(q_v0 − q_vs(T)), to |ΔT| < 1e-10 K. `qvs_T` (≥ 0) is
/// q_vs(T, p) where the caller has it already (the same bytes as computing it: it saves one
/// exponential); negative: computed here.
Adjusted saturation_adjustment(double T, double qv, double qc, double p, const Constants& k = {}, double qvs_T = -1.0);

/// @brief Kessler autoconversion plus accretion, dq_r/dt = 0.001 max(q_c − 0.001, 0)
/// + 2.2 q_c q_r^0.875 (1/s).
double kessler_rain_production(double qc, double qr);

/// @brief Rain evaporation rate (1/s, ≥ 0) in subsaturated air (SPEC §7a; cgs inside: ρ in
/// g/cm³, p in hPa), not capped: callers cap it by the rain there is.
double rain_evaporation_rate(double rho, double qr, double qv, double qvs, double p);

/// @brief Terminal velocity of rain, v_t = 36.34 (ρ q_r)^0.1364 √(ρ_surface / ρ) m/s with
/// ρ q_r in g/cm³ (ρ in kg/m³).
double rain_terminal_velocity(double rho, double qr, double rho_surface);

/// @brief Marshall–Palmer slope λ = 4.1 R^{−0.21} mm⁻¹ for a rain rate R in mm/h.
double marshall_palmer_lambda(double rain_rate_mm_h);

/// @brief Fall speed of a drop of diameter D (mm): v(D) = 9.65 − 10.3 e^{−0.6 D} m/s.
double drop_fall_speed(double diameter_mm);

}  // namespace wg::sim
