#pragma once
// urtrace's inverse kinematics before the closed-form rewrite: the benchmark's same-run baseline.

#include "urtrace/robot/kinematics.hpp"

namespace urtrace::bench {

/// The previous inverse_kinematics(), unchanged in its results and its cost.
IkResult previous_inverse_kinematics(const RobotModel& model, const Pose& pose,
                                     const IkOptions& options = {});

}  // namespace urtrace::bench
