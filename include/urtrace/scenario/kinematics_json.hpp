#pragma once
// JSON documents of `urtrace fk` and `urtrace ik`.

#include <nlohmann/json.hpp>

#include "urtrace/robot/kinematics.hpp"

namespace urtrace {

/// The flange pose of `q` in `frame`: position_m, rotation_matrix (row-major), rpy_rad, pose
/// [x, y, z, rx, ry, rz] (UR's rotation-vector form, as `ik --pose` takes it).
nlohmann::json fk_json(const RobotModel& robot, const Joints& q, BaseFrame frame);

/// Every IK solution of `target` (given in `frame`) with its branch and limit check.
nlohmann::json ik_json(const RobotModel& robot, const Pose& target, BaseFrame frame,
                       const IkResult& result);

/// "base" or "base_link".
const char* to_string(BaseFrame frame);

}  // namespace urtrace
