#pragma once
// Timing laws s(t) along a contour, at rest at both ends: the quintic law over a given duration,
// and the time-optimal law under joint speed and acceleration limits along the path
// (reference/methods.md; TOPP-RA, Pham & Pham 2018, "A new approach to time-optimal path
// parameterization based on reachability analysis", IEEE T-RO 34(3)).

#include <cmath>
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

/// The limits a time-optimal timing keeps: |q̇_j| ≤ speed, |q̈_j| ≤ accel, |q⃛_j| ≤ jerk,
/// ṡ ≤ path_speed.
struct TimingLimits {
  Joints speed_rad_s = Joints::Constant(INFINITY);
  Joints accel_rad_s2 = Joints::Constant(INFINITY);
  Joints jerk_rad_s3 = Joints::Constant(INFINITY);
  double path_speed_m_s = INFINITY;
  /// Each cell's own path speed bound (a G-code feed, a waypoint's speed; NaN or +∞: none), with
  /// path_speed_m_s over all; empty: none.
  std::vector<double> cell_path_speed_m_s;
  /// The path speed bound of cell k: the lower of the two.
  double path_speed_at(std::size_t k) const {
    const double c = k < cell_path_speed_m_s.size() ? cell_path_speed_m_s[k] : INFINITY;
    return std::isnan(c) ? path_speed_m_s : std::min(path_speed_m_s, c);
  }
  /// The period of the signal whose jerk is bounded [s]: where the path's curvature jumps (a
  /// line meeting an arc) the acceleration steps by Δq''·ṡ², which that signal sees as a jerk of
  /// Δa/period.
  double jerk_period_s = 0.001;
};

/// Where a timing runs at a limit: the limit ("joint 2 speed", "joint 4 acceleration", "path
/// speed"), the longest arc-length interval it holds on and its share of the path.
struct BindingLimit {
  std::string limit;
  double from_m = 0, to_m = 0;  ///< the longest interval it binds on
  double share = 0;             ///< the fraction of the path's length where it binds
  Vec3 at_m = Vec3::Zero();     ///< the tool's point in that interval's middle
};

/// A point where the path's curvature jumps (a line meeting an arc), at which a jerk bound holds
/// the speed: its arc length and point, the path speed there and whether that hold binds.
struct CurvatureJump {
  double s_m = 0;
  Vec3 at_m = Vec3::Zero();
  double speed_m_s = 0;
  bool binds = false;
};

/// A timing tabulated on a grid of arc length: ṡ² at every grid point and constant path
/// acceleration s̈ within each cell, so that s(t) is a quadratic in t in each cell; with a jerk
/// bound, then averaged over a moving window of `window_s()` (s(t) the mean of the tabulated s
/// over [t − w, t]: ṡ and s̈ are the means of the tabulated ones and s⃛ = Δs̈/w is bounded),
/// which lengthens it by w. Build it with time_optimal_timing(); stretched() slows it uniformly.
class TabulatedTiming {
 public:
  double length_m() const { return s_m_.back(); }
  double duration_s() const { return t_s_.back() + window_s_; }
  /// The duration of the time-optimal timing without a jerk bound this one was made from,
  /// stretched as this one is: duration_s() minus it is what bounding the jerk cost.
  double unbounded_jerk_duration_s() const { return unbounded_s_ * stretch_; }
  /// The duration before stretched() (optimal under every limit, jerk included).
  double optimal_duration_s() const { return duration_s() / stretch_; }
  double window_s() const { return window_s_; }
  double s(double t) const;        ///< arc length at t [m] (clamped to [0, L] outside [0, T])
  double s_dot(double t) const;    ///< ds/dt [m/s]
  double s_ddot(double t) const;   ///< d²s/dt² [m/s²]
  double s_dddot(double t) const;  ///< d³s/dt³ [m/s³] (0 without a window: the law is not C²)
  /// The same path speed profile in time scaled by duration_s/duration_s(): ṡ falls by that
  /// factor, s̈ by its square and s⃛ by its cube everywhere. Requires duration_s ≥ duration_s().
  TabulatedTiming stretched(double duration_s) const;
  const std::vector<double>& s_m() const { return s_m_; }
  /// ṡ² of the tabulated law (before the window's averaging) at each grid point
  const std::vector<double>& speed_sq() const { return x_; }
  /// The limits that bind (the largest share first) at the optimum, jerk included.
  const std::vector<BindingLimit>& binding() const { return binding_; }
  /// The curvature jumps a jerk bound held the speed at (none without a jerk bound)
  const std::vector<CurvatureJump>& curvature_jumps() const { return jumps_; }
  /// Rounds of local slowing the jerk window needed to keep speed and acceleration (0 without)
  int rounds() const { return rounds_; }

  friend TabulatedTiming time_optimal_timing(const PathDerivatives&, const TimingLimits&);
  // the passes alone (src/path/timing.cpp), which time_optimal_timing() repeats
  friend TabulatedTiming time_optimal_passes(const PathDerivatives&, const TimingLimits&,
                                             const std::vector<double>&, const std::vector<double>&,
                                             double);

 private:
  std::size_t cell_at(double t) const;
  // the tabulated (unaveraged) law and its integral ∫₀ᵗ s
  double raw_s(double t) const;
  double raw_s_dot(double t) const;
  double raw_s_ddot(double t) const;
  double raw_integral(double t) const;
  // per grid point: s, ṡ², the time its cell starts, ∫₀ᵗ s then; per cell: its duration (a cell
  // ending at a stop may be followed by a dwell before the next starts)
  std::vector<double> s_m_, x_, t_s_, integral_, dt_;
  std::vector<BindingLimit> binding_;
  std::vector<CurvatureJump> jumps_;
  double window_s_ = 0, unbounded_s_ = 0, stretch_ = 1;
  int rounds_ = 0;
};

/// The time-optimal rest-to-rest timing of `path` under `limits`. Speed and acceleration: every
/// limit held at both ends of every cell with the cell's constant s̈; the largest controllable
/// ṡ² of each grid point computed backward from rest at the end, then the largest s̈ forward from
/// rest at the start (TOPP-RA); where q' jumps between cells (a sharp corner) the path stops.
/// A finite jerk bound adds the moving window, as short as keeps every joint's jerk within it,
/// holds the speed where the curvature jumps so that the acceleration's step there stays within
/// half the bound times jerk_period_s, and slows the path locally (each cell's limits scaled)
/// wherever averaging would carry a limit over, until none is. Throws Error(Infeasible) naming the
/// point where the path cannot be followed at any speed (a singularity), Error(BadInput) if the
/// grid is malformed or nothing bounds the speed.
TabulatedTiming time_optimal_timing(const PathDerivatives& path, const TimingLimits& limits);

}  // namespace urtrace
