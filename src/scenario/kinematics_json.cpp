#include "urtrace/scenario/kinematics_json.hpp"

#include "urtrace/io/json.hpp"

namespace urtrace {
namespace {

nlohmann::json pose_json(const Pose& pose) {
  nlohmann::json j;
  j["position_m"] = json_array(pose.p);
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rows.push_back(json_array(pose.R.row(r).transpose()));
  j["rotation_matrix"] = rows;
  j["rpy_rad"] = json_array(rpy_from_rotation(pose.R));
  const Vec3 rv = rotvec_from_rotation(pose.R);
  j["pose"] = {pose.p.x(), pose.p.y(), pose.p.z(), rv.x(), rv.y(), rv.z()};
  return j;
}

}  // namespace

const char* to_string(BaseFrame frame) {
  return frame == BaseFrame::Base ? "base" : "base_link";
}

nlohmann::json fk_json(const RobotModel& robot, const Joints& q, BaseFrame frame) {
  nlohmann::json j = pose_json(pose_in_frame(forward_kinematics(robot, q), frame));
  j["robot"] = robot.name;
  j["frame"] = to_string(frame);
  j["q_rad"] = json_array(q);
  const Singularity s = classify_singularity(robot, q, 1e-6);
  j["manipulability_m3"] = manipulability(robot, q);
  j["singular"] = {{"wrist", s.wrist}, {"elbow", s.elbow}, {"shoulder", s.shoulder}};
  return j;
}

nlohmann::json ik_json(const RobotModel& robot, const Pose& target, BaseFrame frame,
                       const IkResult& result) {
  nlohmann::json j;
  j["robot"] = robot.name;
  j["frame"] = to_string(frame);
  j["target"] = pose_json(target);
  j["status"] = to_string(result.status);
  if (!result.reason.empty()) j["reason"] = result.reason;
  if (result.status == IkStatus::Unreachable) j["excess_m"] = result.excess_m;
  nlohmann::json sols = nlohmann::json::array();
  for (const IkSolution& s : result) {
    sols.push_back({{"q_rad", json_array(s.q)},
                    {"branch",
                     {{"shoulder", s.branch.shoulder_left ? "left" : "right"},
                      {"elbow", s.branch.elbow_up ? "up" : "down"},
                      {"wrist", s.branch.wrist_flip ? "flip" : "noflip"}}},
                    {"within_limits", s.within_limits},
                    {"distance_to_seed_rad", s.distance}});
  }
  j["solutions"] = sols;
  return j;
}

}  // namespace urtrace
