#pragma once
// The vector types every module speaks in — a point or direction in space, a rotation, the six
// joint values of a UR arm (angles, speeds, torques or gains, by joint 1 to 6) — and the bounds
// every angle and length urtrace reads is checked against.

#include <Eigen/Core>

namespace urtrace {

using Vec3 = Eigen::Vector3d;                ///< [m] unless a name says otherwise
using Mat3 = Eigen::Matrix3d;                ///< a rotation matrix
using Joints = Eigen::Matrix<double, 6, 1>;  ///< one value per joint, base first

/// The largest angle urtrace reads [rad] (rotation vectors, roll-pitch-yaw, joint seeds): beyond
/// it a double holds an angle no better than about 1e-10 rad, and 2π-equivalents lose meaning.
constexpr double kMaxAngleRad = 1e6;
/// The largest coordinate or length urtrace reads [m]: no arm reaches a thousandth of it, and
/// every product of two stays finite.
constexpr double kMaxLengthM = 1e3;

}  // namespace urtrace
