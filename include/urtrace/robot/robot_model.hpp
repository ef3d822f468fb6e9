#pragma once
// The UR parameter table: the single source of truth for kinematics, dynamics, limits and the
// MJCF model MuJoCo simulates. A RobotModel is immutable and shared by every thread.

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "urtrace/types.hpp"

namespace urtrace {

/// Mass properties of one link; the inertia is a solid-cylinder approximation (no official
/// inertia tensors are published for the UR5, reference/ur5.md §1.2).
struct LinkInertial {
  double mass_kg = 0;
  Vec3 com_m = Vec3::Zero();  ///< centre of mass in DH frame i (UR's "dynamics" convention)
  double radius_m = 0;        ///< cylinder radius of the inertia approximation
  double length_m = 0;        ///< cylinder length of the inertia approximation
  bool along_link = false;    ///< cylinder along the link's a-direction (else along its joint axis)
};

/// A capsule of the arm's collision model, in the coordinates of link i's body (DH frame i-1
/// turned by q_i about its z axis).
struct LinkCapsule {
  Vec3 from_m = Vec3::Zero();
  Vec3 to_m = Vec3::Zero();
  double radius_m = 0;
};

/// One UR arm: standard DH parameters (UR convention: a along x_i, d along z_{i-1}), mass
/// properties, limits and a capsule model. Angles in rad, lengths in m.
struct RobotModel {
  std::string name;         ///< "ur5", "ur5e", ...
  std::string description;  ///< human-readable name
  std::string sources;      ///< where the numbers come from
  std::array<double, 6> d{}, a{}, alpha{};
  std::array<LinkInertial, 6> links{};
  std::array<LinkCapsule, 6> capsules{};
  Joints q_min = Joints::Zero(), q_max = Joints::Zero();  ///< joint position limits [rad]
  Joints speed_max = Joints::Zero();                      ///< joint speed limits [rad/s]
  Joints torque_max = Joints::Zero();                     ///< joint torque limits [N·m]
  int servo_rate_hz = 125;  ///< rate at which the real controller takes servoj set-points
  /// Rated payload [kg] (UR5: 5 kg, reference/ur5.md §1.5; UR3 3 kg, UR10 10 kg: UR's data sheets)
  double payload_max_kg = 5.0;

  /// Longest distance from the shoulder (frame-1 origin) to the wrist centre (frame-3 origin).
  double arm_reach_m() const;
};

/// The robot named `name` ("ur5", "ur5e", ...); throws Error(BadInput) naming the value and the
/// known names otherwise.
const RobotModel& robot_model(std::string_view name);

/// Every name robot_model() accepts.
std::vector<std::string> robot_names();

}  // namespace urtrace
