// Thermodynamics and microphysics at SPEC §7a's chosen points: the values there come from
// the formulas' sources (Kessler/DCMIP, Bolton 1980, Marshall–Palmer) evaluated by hand, and
// the conservation laws the adjustment must keep are checked on their own.
#include <worldgen/sim/thermo.h>

#include <cmath>

#include <gtest/gtest.h>

namespace wg::sim {
namespace {

constexpr double kP = 100000.0;  // 1000 hPa

TEST(Thermo, SaturationMixingRatioAtSpecPoints) {
  EXPECT_NEAR(saturation_mixing_ratio(273.15, kP), 0.00384, 5e-6);
  EXPECT_NEAR(saturation_mixing_ratio(293.15, kP), 0.01471, 5e-6);
  EXPECT_NEAR(saturation_mixing_ratio(303.15, kP), 0.02668, 5e-6);
  EXPECT_NEAR(saturation_mixing_ratio_bolton(273.15, kP), 0.00383, 5e-6);
  EXPECT_NEAR(saturation_mixing_ratio_bolton(293.15, kP), 0.01488, 5e-6);
  EXPECT_NEAR(saturation_mixing_ratio_bolton(303.15, kP), 0.02758, 5e-6);
  // inversely proportional to pressure in the Kessler form
  EXPECT_NEAR(saturation_mixing_ratio(293.15, 50000.0), 2.0 * saturation_mixing_ratio(293.15, kP), 1e-15);
}

TEST(Thermo, SaturationAdjustmentConvergesToTheSpecState) {
  const Adjusted a = saturation_adjustment(293.15, 0.020, 0.0, kP);
  EXPECT_NEAR(a.T, 296.906, 5e-4);
  EXPECT_NEAR(a.qv, 0.018493, 5e-7);
  EXPECT_NEAR(a.qc, 0.001507, 5e-7);
  EXPECT_LT(a.iterations, 10);
  // what it must conserve, exactly: total water and T + (L_v / c_p) q_v
  const Constants k;
  EXPECT_NEAR(a.qv + a.qc, 0.020, 1e-15);
  EXPECT_NEAR(a.T + k.Lv / k.cp * a.qv, 293.15 + k.Lv / k.cp * 0.020, 1e-9);
  // and end saturated
  EXPECT_NEAR(a.qv, saturation_mixing_ratio(a.T, kP), 1e-12);
  // one linearised step is 7 % off (SPEC): the iteration matters
  const double lc = k.Lv / k.cp, q0 = saturation_mixing_ratio(293.15, kP);
  const double d = 293.15 - 36.0, dq = q0 * 17.27 * 237.0 / (d * d);
  const double qc_linear = (0.020 - q0) / (1.0 + lc * dq);
  EXPECT_NEAR(qc_linear, 0.001618, 5e-6);
}

TEST(Thermo, MixingTwoSaturatedParcelsCondenses) {
  // the paper's mechanism: saturated air at 0 °C and at 20 °C mixed in equal parts
  const double q1 = saturation_mixing_ratio(273.15, kP), q2 = saturation_mixing_ratio(293.15, kP);
  const double T = 0.5 * (273.15 + 293.15), qv = 0.5 * (q1 + q2);
  EXPECT_NEAR(T, 283.15, 1e-12);
  EXPECT_NEAR(qv, 0.0092739, 5e-7);
  EXPECT_NEAR(qv / saturation_mixing_ratio(T, kP), 1.20, 0.01);  // RH ≈ 120 %
  const Adjusted a = saturation_adjustment(T, qv, 0.0, kP);
  EXPECT_NEAR(a.T, 284.792, 5e-4);
  EXPECT_NEAR(a.qv, 0.0086152, 5e-7);
  EXPECT_NEAR(a.qc, 0.00065867, 5e-8);
}

TEST(Thermo, SubsaturatedAirEvaporatesCloudAndNeverCondenses) {
  // unsaturated, no cloud: nothing happens
  const Adjusted a = saturation_adjustment(293.15, 0.005, 0.0, kP);
  EXPECT_EQ(a.T, 293.15);
  EXPECT_EQ(a.qv, 0.005);
  EXPECT_EQ(a.qc, 0.0);
  // a little cloud in dry air: all of it evaporates, cooling the air by L_v/c_p per unit
  const Constants k;
  const Adjusted b = saturation_adjustment(293.15, 0.005, 0.0004, kP);
  EXPECT_EQ(b.qc, 0.0);
  EXPECT_NEAR(b.qv, 0.0054, 1e-15);
  EXPECT_NEAR(b.T, 293.15 - k.Lv / k.cp * 0.0004, 1e-12);
  // much cloud in nearly saturated air: part evaporates, the rest stays, saturated
  const Adjusted c = saturation_adjustment(293.15, 0.0140, 0.003, kP);
  EXPECT_GT(c.qc, 0.0);
  EXPECT_LT(c.qc, 0.003);
  EXPECT_NEAR(c.qv, saturation_mixing_ratio(c.T, kP), 1e-12);
  EXPECT_NEAR(c.qv + c.qc, 0.017, 1e-15);
}

TEST(Thermo, AKnownSaturationRatioChangesNoBitOfTheAdjustment) {
  // the physics passes q_vs(T) where it has it (decision 72): the answer must be the one the
  // adjustment finds alone, bit for bit, and its q_vs the ratio at its own T
  int saturated = 0;
  for (double T : {255.0, 273.15, 288.4, 301.7})
    for (double rh : {0.3, 0.97, 1.0, 1.05, 1.3})
      for (double qc : {0.0, 1e-14, 2e-9, 4e-4, 3e-3}) {
        const double qv = rh * saturation_mixing_ratio(T, kP);
        const Adjusted alone = saturation_adjustment(T, qv, qc, kP);
        const Adjusted told = saturation_adjustment(T, qv, qc, kP, {}, saturation_mixing_ratio(T, kP));
        EXPECT_EQ(alone.T, told.T) << T << " " << rh << " " << qc;
        EXPECT_EQ(alone.qv, told.qv) << T << " " << rh << " " << qc;
        EXPECT_EQ(alone.qc, told.qc) << T << " " << rh << " " << qc;
        EXPECT_EQ(alone.qvs, saturation_mixing_ratio(alone.T, kP));
        // adjusted again, from its own answer and the ratio it returned (the physics' next sub-step)
        const Adjusted again = saturation_adjustment(alone.T, alone.qv, alone.qc, kP);
        const Adjusted again_told = saturation_adjustment(alone.T, alone.qv, alone.qc, kP, {}, alone.qvs);
        EXPECT_EQ(again.T, again_told.T);
        EXPECT_EQ(again.qv, again_told.qv);
        EXPECT_EQ(again.qc, again_told.qc);
        saturated += alone.qc > 0.0;
      }
  EXPECT_GT(saturated, 20);  // both branches are visited
}

TEST(Thermo, KesslerRates) {
  // autoconversion only above 1 g/kg of cloud water
  EXPECT_EQ(kessler_rain_production(0.0008, 0.0), 0.0);
  EXPECT_NEAR(kessler_rain_production(0.002, 0.0), 1e-6, 1e-18);
  // accretion 2.2 q_c q_r^0.875: q_c = 1 g/kg, q_r = 1 g/kg → 2.2e-3 · 1e-3^0.875
  EXPECT_NEAR(kessler_rain_production(0.001, 0.001), 2.2e-3 * std::exp(0.875 * std::log(1e-3)), 1e-15);
  EXPECT_NEAR(kessler_rain_production(0.001, 0.001), 2.2e-3 * 2.3714e-3, 1e-9);  // 10^−2.625 = 2.3714e-3
  // evaporation: none in saturated air, positive below saturation, growing with the deficit
  const double rho = 1.2, qvs = saturation_mixing_ratio(288.15, kP);
  EXPECT_EQ(rain_evaporation_rate(rho, 0.001, qvs, qvs, kP), 0.0);
  const double e1 = rain_evaporation_rate(rho, 0.001, 0.9 * qvs, qvs, kP), e2 = rain_evaporation_rate(rho, 0.001, 0.5 * qvs, qvs, kP);
  EXPECT_GT(e1, 0.0);
  EXPECT_NEAR(e2 / e1, 5.0, 1e-12);  // linear in (q_vs − q_v)
  // the formula at one point by hand (cgs): ρq_r = 1.2e-6 g/cm³, p = 1000 hPa
  const double rq = 1.2e-6, vent = (1.6 + 124.9 * std::pow(rq, 0.2046)) * std::pow(rq, 0.525);
  EXPECT_NEAR(e1, vent / (2.55e6 / (1000.0 * qvs) + 5.4e5) * 0.1 / 1.2e-3, 1e-15);
}

TEST(Thermo, TerminalVelocityAndDropSizesAtSpecValues) {
  // 1 g/m³ of rain at the surface: ρ q_r = 1e-6 g/cm³
  const double rho = 1.2;
  EXPECT_NEAR(rain_terminal_velocity(rho, 1e-3 / rho, rho), 5.52, 0.005);
  EXPECT_NEAR(rain_terminal_velocity(rho, 1e-4 / rho, rho), 4.03, 0.005);
  EXPECT_NEAR(rain_terminal_velocity(rho, 5e-3 / rho, rho), 6.88, 0.005);
  EXPECT_EQ(rain_terminal_velocity(rho, 0.0, rho), 0.0);
  // thinner air aloft: faster by √(ρ_s / ρ)
  EXPECT_NEAR(rain_terminal_velocity(0.6, 1e-3 / 0.6, 1.2), 5.52 * std::sqrt(2.0), 0.01);
  EXPECT_NEAR(drop_fall_speed(1.0), 4.00, 0.005);
  EXPECT_NEAR(drop_fall_speed(2.0), 6.55, 0.005);
  EXPECT_NEAR(drop_fall_speed(5.0), 9.14, 0.005);
  // Marshall–Palmer: λ(1 mm/h) = 4.1 mm⁻¹, λ ∝ R^−0.21
  EXPECT_NEAR(marshall_palmer_lambda(1.0), 4.1, 1e-12);
  EXPECT_NEAR(marshall_palmer_lambda(10.0), 4.1 * std::pow(10.0, -0.21), 1e-12);
}

}  // namespace
}  // namespace wg::sim
