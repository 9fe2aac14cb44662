// Chi-square goodness of fit for the renderer's sampling tests (Mitsuba's chi2.py), shared by
// render/{phase,bsdf,sky,sampling}_test.cpp (a test header: built into the test binary only).
#pragma once

#include <cmath>
#include <limits>
#include <vector>

namespace wg::render::testing {

struct ChiSquare {
  double stat = 0;
  int dof = 0;
};

/// Pearson's statistic; bins expecting fewer than 5 are pooled into one; a count in a bin
/// expecting exactly 0 makes the statistic infinite.
inline ChiSquare chi_square(const std::vector<double>& observed, const std::vector<double>& expected) {
  ChiSquare r;
  double pooled_o = 0, pooled_e = 0;
  int bins = 0;
  for (size_t i = 0; i < observed.size(); ++i) {
    if (expected[i] <= 0.0) {
      if (observed[i] > 0.0) r.stat = std::numeric_limits<double>::infinity();
    } else if (expected[i] < 5.0) {
      pooled_o += observed[i];
      pooled_e += expected[i];
    } else {
      r.stat += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
      ++bins;
    }
  }
  if (pooled_e > 0.0) {
    r.stat += (pooled_o - pooled_e) * (pooled_o - pooled_e) / pooled_e;
    ++bins;
  }
  r.dof = bins - 1;
  return r;
}

/// The chi-square statistic exceeded with probability 1e-4 under the null hypothesis
/// (Wilson–Hilferty: (X/k)^{1/3} is nearly normal with mean 1 − 2/(9k), variance 2/(9k)).
inline double chi_square_threshold(int dof) {
  constexpr double kZ = 3.719016485455709;  // standard normal quantile 1 − 1e-4
  const double k = double(dof), a = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - a + kZ * std::sqrt(a), 3.0);
}

}  // namespace wg::render::testing
