#include "urtrace/metrics/step_response.hpp"

#include <algorithm>
#include <cmath>

namespace urtrace {

StepFigures step_figures(const std::vector<double>& y, const std::vector<double>& y_ref, double dt,
                         double start, double target, int arrival, double band) {
  StepFigures f;
  f.step_rad = target - start;
  if (y.empty()) return f;
  f.final_error_rad = target - y.back();
  const int n = static_cast<int>(y.size());
  arrival = std::clamp(arrival, 0, n - 1);
  for (int i = 0; i <= arrival && i < int(y_ref.size()); ++i)
    f.peak_error_rad = std::max(f.peak_error_rad, std::abs(y_ref[i] - y[i]));
  const double size = std::abs(f.step_rad);
  if (size < 1e-12) return f;
  const double dir = f.step_rad > 0 ? 1 : -1;
  // progress 0 at the start, 1 at the target
  auto progress = [&](double v) { return dir * (v - start) / size; };
  double peak = -INFINITY;
  int t10 = -1, t90 = -1, last_out = -1;
  for (int i = 0; i < n; ++i) {
    const double p = progress(y[i]);
    peak = std::max(peak, p);
    if (t10 < 0 && p >= 0.1) t10 = i;
    if (t90 < 0 && p >= 0.9) t90 = i;
    if (i >= arrival && std::abs(1 - p) > band) last_out = i;
  }
  f.overshoot_pct = std::max(0.0, (peak - 1) * 100);
  f.rise_time_s = (t10 >= 0 && t90 >= 0) ? (t90 - t10) * dt : NAN;
  f.settling_time_s = last_out == n - 1 ? NAN : last_out < 0 ? 0.0 : (last_out + 1 - arrival) * dt;
  return f;
}

}  // namespace urtrace
