#pragma once
// Closed-form kinematics of the UR family in the DH base frame: forward kinematics, all eight
// inverse-kinematics branches (reference/ur5.md §2), the geometric Jacobian, manipulability and
// singularity classification. All functions are pure: (model, input) -> value.

#include <array>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "urtrace/robot/robot_model.hpp"

namespace urtrace {

using Jacobian = Eigen::Matrix<double, 6, 6>;

/// A rigid transform: position [m] and rotation matrix.
struct Pose {
  Vec3 p = Vec3::Zero();
  Mat3 R = Mat3::Identity();
};

/// The frame every pose is expressed in. `Base` is DH frame 0 (the UR controller's base frame);
/// `BaseLink` is ROS `base_link`, which is Base turned by π about z (ur_kinematics/ur_kin.h).
enum class BaseFrame { Base, BaseLink };

/// Pose of the tool flange (DH frame 6) in DH frame 0.
Pose forward_kinematics(const RobotModel& model, const Joints& q);

/// Poses of DH frames 0..6 in DH frame 0 (frames[0] is the identity).
std::array<Pose, 7> link_frames(const RobotModel& model, const Joints& q);

/// World end points (DH frame 0) of link `link`'s collision capsule (0-5, RobotModel::capsules)
/// at q, given frames = link_frames(model, q): body i is DH frame i turned by q_i about its z axis.
void capsule_segment(const RobotModel& model, const std::array<Pose, 7>& frames, const Joints& q,
                     int link, Vec3& from, Vec3& to);

/// Geometric Jacobian (6×6) of the flange origin in DH frame 0: rows 0-2 linear velocity
/// [m/s per rad/s], rows 3-5 angular velocity.
Jacobian geometric_jacobian(const RobotModel& model, const Joints& q);

/// Yoshikawa's manipulability sqrt(det(J Jᵀ)) = |det J| [m³].
double manipulability(const RobotModel& model, const Joints& q);

/// Which of the UR's three singularities a configuration is near (reference/ur5.md §2).
struct Singularity {
  bool wrist = false;     ///< |sin q5| below tolerance: axes 4 and 6 parallel
  bool elbow = false;     ///< |sin q3| below tolerance: arm stretched or folded
  bool shoulder = false;  ///< wrist centre on the shoulder cylinder's boundary
  double sin_q5 = 0, sin_q3 = 0;
  double shoulder_m = 0;  ///< a2·c2 + a3·c23 + d5·s234 [m]; zero at the shoulder singularity
  bool any() const { return wrist || elbow || shoulder; }
};
Singularity classify_singularity(const RobotModel& model, const Joints& q, double tolerance = 1e-6);

/// Outcome of inverse kinematics.
enum class IkStatus {
  Solved,       ///< at least one solution, none singular
  Singular,     ///< wrist-singular pose: q6 taken from the seed (q4 + q6 is what is fixed)
  Unreachable,  ///< no solution: see IkResult::reason
};
const char* to_string(IkStatus status);

/// The branch of one IK solution (2 × 2 × 2 = 8 branches).
struct IkBranch {
  bool shoulder_left = false;  ///< sign of the ±acos term in q1
  bool elbow_up = false;       ///< the elbow lies above the shoulder–wrist line
  bool wrist_flip = false;     ///< q5 < 0
  std::string label() const;   ///< e.g. "shoulder-left/elbow-up/wrist-noflip"
};

struct IkSolution {
  Joints q = Joints::Zero();
  IkBranch branch{};
  bool within_limits = false;  ///< every joint inside the model's position limits
  double distance = 0;         ///< Euclidean distance to the seed [rad] (0 without one)
};

struct IkResult {
  IkStatus status = IkStatus::Unreachable;
  std::array<IkSolution, 8> solutions{};
  int count = 0;
  std::string reason;   ///< why not reachable, or which singularity
  double excess_m = 0;  ///< how far the pose lies outside the reachable region [m]
  const IkSolution* begin() const { return solutions.data(); }
  const IkSolution* end() const { return solutions.data() + count; }
};

/// The configuration the default branch is chosen near: the base turned to face `first_point`
/// (the arm reaches along -x of DH frame 1 at q1 = 0), upper arm up, elbow up, wrist down.
Joints default_seed(const Vec3& first_point);

/// Options of inverse_kinematics().
struct IkOptions {
  /// Joint values to stay near: each solution joint is moved to its 2π-equivalent nearest the
  /// seed inside the limits, solutions are sorted by distance, and a wrist-singular q6 is taken
  /// from it. Without a seed, angles are wrapped to (-π, π] and q6 = 0 at the wrist singularity.
  std::optional<Joints> seed;
  /// Choose the 2π-equivalents nearest the seed inside the limits (else nearest, ignoring them).
  bool equivalents_inside_limits = true;
  double singular_tolerance = 1e-9;  ///< |sin q5| below which the wrist counts as singular
};

/// Every closed-form solution (up to 8, distinct) placing the flange at `pose` (DH frame 0).
/// Throws Error(BadInput) for a pose with a non-finite entry (field "pose") or a seed with a
/// non-finite value or one beyond ±kMaxAngleRad (field "seed").
IkResult inverse_kinematics(const RobotModel& model, const Pose& pose,
                            const IkOptions& options = {});

/// Angle wrapped to (-π, π].
double wrap_angle(double angle);

/// `value` moved by multiples of 2π as close to `target` as possible inside [lo, hi]
/// (nearest to target regardless of limits if no equivalent is inside).
double nearest_equivalent(double value, double target, double lo, double hi);

/// Rotation matrix from UR's rotation vector (axis × angle [rad]).
Mat3 rotation_from_rotvec(const Vec3& rotvec);
/// UR's rotation vector of a rotation matrix, angle in [0, π].
Vec3 rotvec_from_rotation(const Mat3& R);
/// Rotation matrix from roll, pitch, yaw [rad]: R = Rz(yaw)·Ry(pitch)·Rx(roll) (UR's rpy).
Mat3 rotation_from_rpy(const Vec3& rpy);
/// Roll, pitch, yaw of a rotation matrix, pitch in [-π/2, π/2].
Vec3 rpy_from_rotation(const Mat3& R);

/// Re-express a DH-frame-0 pose in `frame`, and back.
Pose pose_in_frame(const Pose& base_pose, BaseFrame frame);
Pose pose_from_frame(const Pose& frame_pose, BaseFrame frame);

}  // namespace urtrace
