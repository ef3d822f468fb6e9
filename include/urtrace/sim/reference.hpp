#pragma once
// Building joint references: closed-form IK along a timed contour on one continuous branch, and
// joint-space steps for step responses.

#include <optional>

#include <mujoco/mujoco.h>

#include "urtrace/control/reference.hpp"
#include "urtrace/path/contour.hpp"
#include "urtrace/path/timing.hpp"
#include "urtrace/robot/kinematics.hpp"

namespace urtrace {

struct ContourReferenceSpec {
  const Contour* contour = nullptr;
  double duration_s = 1;
  Mat3 tool_rotation = Mat3::Identity();  ///< constant flange orientation in the base frame
  /// Configuration whose branch the path starts on. Given: the path starts at the solution nearest
  /// it, its 2π-equivalents chosen nearest it. Absent: the solution nearest default_seed(), every
  /// joint then shifted by multiples of 2π to centre its path inside the limits.
  std::optional<Joints> start_q;
  /// The master joint (0-based) of the position-domain form, or kAutoMaster: see
  /// choose_master_segments().
  int master = kAutoMaster;
  double dt_s = 0.001;
  /// The timing law: none for the quintic law over duration_s; else this one (whose duration
  /// then replaces duration_s; it must be a whole number of periods dt_s).
  const TabulatedTiming* timing = nullptr;
  /// Error(BadInput) naming the field and the value unless the contour is set, the duration and
  /// period are positive and finite, and the samples (duration/dt + 1) at most kMaxSamples.
  void validate() const;
};

/// The joint path along `contour` for time_optimal_timing(): a grid on every smooth piece
/// (breaks_m()) with cells of at most `max_cell_m`, and at most 0.05 rad of turn on arcs; at each
/// point the IK solution nearest the previous one (starting as make_contour_reference() does),
/// q' = J⁻¹(t, 0) and q'' = J⁻¹((κ, 0) − J̇q'), t the unit tangent and κ the curvature vector,
/// each cell's ends evaluated on the cell's own piece. Throws Error(Infeasible) as
/// make_contour_reference() where a point is out of reach or the branch is lost.
PathDerivatives contour_path_derivatives(const RobotModel& robot, const Contour& contour,
                                         const Mat3& tool_rotation,
                                         const std::optional<Joints>& start_q,
                                         double max_cell_m = 5e-4);

/// Samples the contour at dt with its timing law (quintic, or spec.timing) and solves IK at every
/// sample, staying on one branch; fills q, dq (J⁻¹ times the Cartesian velocity), x, the gravity
/// torque from `plant` and the master segments (choose_master_segments()). Throws Error(Infeasible)
/// naming the point and time where a sample is out of reach, the branch is lost, a joint leaves its
/// limits or the joint speed limit is exceeded.
Reference make_contour_reference(const RobotModel& robot, const mjModel& plant,
                                 const ContourReferenceSpec& spec);

/// Splits `reference` (whose path_q, path_tangent and path_gravity hold its time samples) into
/// position-domain master segments, dropping nodes along which the master does not progress.
/// An explicit `master` (0-based) gives one segment if that joint's motion is strictly monotonic.
/// kAutoMaster: the joint with the largest monotonic travel over the whole path (ties to the
/// lower joint, so the base first); where no joint is monotonic throughout, the joint fastest
/// along the path leads until its share falls below 0.5 of the fastest, which then takes over.
/// Where this is impossible, segments stay empty and position_domain_error says why and where.
void choose_master_segments(Reference& reference, int master);

/// Ramp: every joint moves along the joint-space line, all arriving together, the slowest at
/// its speed limit (the step as the robot can run it). Step: the reference jumps to the target
/// at the first sample (a true step; only small amplitudes stay within the limits).
enum class StepShape { Ramp, Step };
const char* to_string(StepShape shape);

/// A step from `start` to `target` of `shape`, then held until duration_s. Its
/// master-parameterised form is the same line, every slave moving with the master's progress;
/// `master` is 0-based, or kAutoMaster for the joint that moves most (ties to the lower joint).
Reference make_step_reference(const RobotModel& robot, const mjModel& plant, const Joints& start,
                              const Joints& target, int master, StepShape shape, double duration_s,
                              double dt_s);

/// Fills reference.inverse_dynamics: mj_inverse on `plant` at every sample's q, dq and q̈ (central
/// differences of dq; forward at the first sample; zero at the last, which is held after the end).
void fill_inverse_dynamics(const mjModel& plant, Reference& reference);

/// Gravity torque at q (zero velocity) from MuJoCo, using `scratch` as work space.
Joints gravity_torque(const mjModel& plant, mjData& scratch, const Joints& q);

}  // namespace urtrace
