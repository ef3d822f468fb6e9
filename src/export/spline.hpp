#pragma once
// The quintic Hermite segment every part of the export interpolates with (resampling, the followed
// signal, knots) and the run's samples as a spline. Internal to src/export/.

#include <algorithm>
#include <cmath>
#include <vector>

#include "urtrace/export/trajectory_export.hpp"

namespace urtrace::export_detail {

/// The quintic through (p0, v0, a0) at τ = 0 and (p1, v1, a1) at τ = h, as coefficients of τ^i.
struct Quintic {
  double c[6];
  Quintic(double p0, double v0, double a0, double p1, double v1, double a1, double h) {
    const double d = p1 - p0, h2 = h * h, h3 = h2 * h;
    c[0] = p0;
    c[1] = v0;
    c[2] = 0.5 * a0;
    c[3] = (20 * d - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h2) / (2 * h3);
    c[4] = (-30 * d + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h2) / (2 * h3 * h);
    c[5] = (12 * d - 6 * (v1 + v0) * h - (a0 - a1) * h2) / (2 * h3 * h2);
  }
  double p(double t) const {
    return c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
  }
  double v(double t) const {
    return c[1] + t * (2 * c[2] + t * (3 * c[3] + t * (4 * c[4] + t * 5 * c[5])));
  }
  double a(double t) const { return 2 * c[2] + t * (6 * c[3] + t * (12 * c[4] + t * 20 * c[5])); }
  double j(double t) const { return 6 * c[3] + t * (24 * c[4] + t * 60 * c[5]); }
  /// The largest |jerk| on [0, h]: a quadratic, so at an end or at its vertex.
  double jerk_max(double h) const {
    double m = std::max(std::abs(j(0)), std::abs(j(h)));
    if (c[5] != 0) {
      const double t = -24 * c[4] / (120 * c[5]);
      if (t > 0 && t < h) m = std::max(m, std::abs(j(t)));
    }
    return m;
  }
};

/// The samples' accelerations: central differences of their velocities, second-order one-sided
/// ones at the ends (a velocity starting as t², a quintic start from rest, gives exactly 0 there).
std::vector<Joints> source_accelerations(const SampledTrajectory& s);

/// The sample period in whole nanoseconds; throws Error(BadInput) if it is none or outside (0, 1]
/// s.
long long source_period_ns(const SampledTrajectory& s);

}  // namespace urtrace::export_detail
