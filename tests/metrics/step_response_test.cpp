#include "urtrace/metrics/step_response.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace urtrace {
namespace {

// the unit step response of ω²/(s² + 2ζωs + ω²), in closed form
double second_order(double t, double zeta, double wn) {
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  return 1 - std::exp(-zeta * wn * t) *
                 (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t));
}

// the first t in [lo, hi] at which the response reaches `level` on its first rise (bisection)
double first_crossing(double level, double zeta, double wn, double hi) {
  double lo = 0;
  for (int i = 0; i < 200; ++i) {
    const double mid = (lo + hi) / 2;
    (second_order(mid, zeta, wn) < level ? lo : hi) = mid;
  }
  return hi;
}

TEST(StepFigures, MatchTheClosedFormSecondOrderResponse) {
  const double dt = 1e-5, wn = 20;
  for (double zeta : {0.2, 0.5, 0.8}) {
    const double start = 0.3, target = -0.2;  // a falling step: the figures use |step|
    std::vector<double> y;
    for (int i = 0; i * dt < 3.0; ++i)
      y.push_back(start + (target - start) * second_order(i * dt, zeta, wn));
    const StepFigures f = step_figures(y, {}, dt, start, target, 0);
    // overshoot 100·exp(-πζ/√(1-ζ²)) at the first peak, t = π/ω_d
    EXPECT_NEAR(f.overshoot_pct,
                100 * std::exp(-std::numbers::pi * zeta / std::sqrt(1 - zeta * zeta)), 1e-6)
        << zeta;
    // 10-90 % rise time from the closed form's own crossings
    const double t_peak = std::numbers::pi / (wn * std::sqrt(1 - zeta * zeta));
    const double rise =
        first_crossing(0.9, zeta, wn, t_peak) - first_crossing(0.1, zeta, wn, t_peak);
    EXPECT_NEAR(f.rise_time_s, rise, 2 * dt) << zeta;
    // settling (2 %): the last time the closed form is outside the band, scanned backwards
    double last_out = 0;
    for (double t = 3.0; t > 0; t -= dt / 10)
      if (std::abs(1 - second_order(t, zeta, wn)) > 0.02) {
        last_out = t;
        break;
      }
    EXPECT_NEAR(f.settling_time_s, last_out, 2 * dt) << zeta;
    const double t_end = static_cast<double>(y.size() - 1) * dt;
    EXPECT_NEAR(f.final_error_rad, (target - start) * (1 - second_order(t_end, zeta, wn)), 1e-12);
  }
}

TEST(StepFigures, SettlingCountsFromTheArrivalAndThePeakErrorStopsThere) {
  // a ramp from 0 to 1 over 100 samples, followed with a lag of 5 samples, then an exponential
  // approach: settled when e^{-(t - t_a)/τ} ≤ 2 %, i.e. τ ln 50 after the arrival
  const double dt = 1e-3, tau = 0.02;
  const int arrival = 100;
  std::vector<double> y, ref;
  for (int i = 0; i < 1000; ++i) {
    const double r = std::min(1.0, i / 100.0);
    ref.push_back(r);
    y.push_back(i < arrival ? std::max(0.0, (i - 5) / 100.0)
                            : 1 - 0.05 * std::exp(-(i - arrival) * dt / tau));
  }
  const StepFigures f = step_figures(y, ref, dt, 0, 1, arrival);
  EXPECT_NEAR(f.peak_error_rad, 0.05, 1e-12);
  EXPECT_NEAR(f.settling_time_s, tau * std::log(0.05 / 0.02), 1.5 * dt);
  EXPECT_EQ(f.overshoot_pct, 0);
  // a response inside the band from the arrival on has settled at once
  std::vector<double> exact = ref;
  EXPECT_EQ(step_figures(exact, ref, dt, 0, 1, arrival).settling_time_s, 0);
  // one that never enters it has not settled
  std::vector<double> stuck(1000, 0.5);
  EXPECT_TRUE(std::isnan(step_figures(stuck, ref, dt, 0, 1, arrival).settling_time_s));
}

}  // namespace
}  // namespace urtrace
