#pragma once
// Timing laws s(t) along a contour, at rest at both ends: the quintic law over a given duration,
// and the time-optimal law under joint speed and acceleration limits along the path
// (reference/methods.md; TOPP-RA, Pham & Pham 2018, "A new approach to time-optimal path
// parameterization based on reachability analysis", IEEE T-RO 34(3)).

#include <string>
#include <vector>

#include "urtrace/types.hpp"

namespace urtrace {

/// Quintic rest-to-rest timing law: s(t) = L (10τ³ − 15τ⁴ + 6τ⁵), τ = t/T, with zero velocity
/// and acceleration at both ends. Peak speed 15L/(8T) at τ = 1/2.
struct QuinticTiming {
  double length_m = 0;
  double duration_s = 1;
  double s(double t) const;      ///< arc length at t [m] (clamped to [0, L] outside [0, T])
  double s_dot(double t) const;  ///< ds/dt [m/s]
};

/// A joint path q(s) on a grid of arc length s_0 = 0 < s_1 < … < s_N = L, given by its
/// derivatives q' = dq/ds and q'' = d²q/ds² at both ends of every cell [s_k, s_k+1]: each cell
/// lies on one smooth piece of the path, so where the curvature jumps (a line meeting an arc) the
/// two cells on either side carry their own one-sided values.
struct PathDerivatives {
  std::vector<double> s_m;                 ///< N + 1 grid points, increasing
  std::vector<Joints> dq_begin, dq_end;    ///< q' at s_k and s_k+1 of cell k (N each) [rad/m]
  std::vector<Joints> ddq_begin, ddq_end;  ///< q'' there [rad/m²]
  std::vector<Vec3> point_m;               ///< the tool's point at s_k (N + 1), for messages
};

/// The limits a time-optimal timing keeps: |q̇_j| ≤ speed, |q̈_j| ≤ accel, ṡ ≤ path_speed.
struct TimingLimits {
  Joints speed_rad_s = Joints::Constant(INFINITY);
  Joints accel_rad_s2 = Joints::Constant(INFINITY);
  double path_speed_m_s = INFINITY;
};

/// Where a timing runs at a limit: the limit ("joint 2 speed", "joint 4 acceleration", "path
/// speed"), the arc-length intervals it holds on and their share of the path.
struct BindingLimit {
  std::string limit;
  double from_m = 0, to_m = 0;  ///< the longest interval it binds on
  double share = 0;             ///< the fraction of the path's length where it binds
  Vec3 at_m = Vec3::Zero();     ///< the tool's point in that interval's middle
};

/// A timing tabulated on a grid of arc length: ṡ² at every grid point, constant path
/// acceleration s̈ within each cell, so that s(t) is a quadratic in t in each cell and exact
/// between grid points. Build it with time_optimal_timing(); stretched() slows it uniformly.
class TabulatedTiming {
 public:
  double length_m() const { return s_m_.back(); }
  double duration_s() const { return t_s_.back(); }
  /// The duration of the time-optimal timing this one was stretched from (its own if not).
  double optimal_duration_s() const { return optimal_s_; }
  double s(double t) const;       ///< arc length at t [m] (clamped to [0, L] outside [0, T])
  double s_dot(double t) const;   ///< ds/dt [m/s]
  double s_ddot(double t) const;  ///< d²s/dt² [m/s²] (the cell's constant value)
  /// The same path speed profile in time scaled by duration_s/duration_s(): ṡ falls by that
  /// factor and s̈ by its square everywhere. Requires duration_s ≥ duration_s().
  TabulatedTiming stretched(double duration_s) const;
  const std::vector<double>& s_m() const { return s_m_; }
  const std::vector<double>& t_s() const { return t_s_; }
  const std::vector<double>& speed_sq() const { return x_; }  ///< ṡ² at each grid point
  /// The limits that bind (the largest first), as time_optimal_timing() found them.
  const std::vector<BindingLimit>& binding() const { return binding_; }

  friend TabulatedTiming time_optimal_timing(const PathDerivatives&, const TimingLimits&);

 private:
  std::size_t cell_at(double t) const;
  std::vector<double> s_m_, x_, t_s_;
  std::vector<BindingLimit> binding_;
  double optimal_s_ = 0;
};

/// The time-optimal rest-to-rest timing of `path` under `limits`, holding every limit at both
/// ends of every cell with the cell's constant s̈: the largest controllable ṡ² of each grid point
/// is computed backward from rest at the end, then the largest s̈ forward from rest at the start
/// (TOPP-RA). Throws Error(Infeasible) naming the point where the path cannot be followed at any
/// speed (a joint's q' unbounded: a singularity), Error(BadInput) if the grid is malformed.
TabulatedTiming time_optimal_timing(const PathDerivatives& path, const TimingLimits& limits);

}  // namespace urtrace
