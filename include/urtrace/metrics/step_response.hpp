#pragma once
// Step-response figures of one joint: what the controller does with a step or a ramp to a target
// (overshoot, peak tracking error on the way, settling after the reference arrives, rise time).

#include <vector>

namespace urtrace {

struct StepFigures {
  double step_rad = 0;              ///< target − start
  double overshoot_pct = 0;         ///< largest excursion beyond the target, % of |step|
  double peak_error_rad = 0;        ///< max |y_ref − y| until the reference arrives
  double rise_time_s = 0;           ///< from 10 % to 90 % of the step (NaN if never reached)
  double settling_time_s = 0;       ///< from the reference's arrival until y stays within the band
                                    ///< (0 if it is inside from the arrival on; NaN if never)
  double final_error_rad = 0;       ///< target − y at the last sample
  double residual_speed_rad_s = 0;  ///< max |ẏ| over the last 0.2 s (a settled joint: ~0)
};

/// Figures of samples y(t) (uniform dt, y[i] at t = i·dt) of a move from `start` to `target`
/// whose reference y_ref reaches the target at sample `arrival`, with the settling band
/// ±band·|step| (2 % by default). y_ref may be empty (then peak_error_rad is 0). The residual
/// speed is the caller's to fill (it needs the velocities).
StepFigures step_figures(const std::vector<double>& y, const std::vector<double>& y_ref,
                         double dt_s, double start, double target, int arrival, double band = 0.02);

}  // namespace urtrace
