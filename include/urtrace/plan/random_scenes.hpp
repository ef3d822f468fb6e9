#pragma once
// A seeded generator of whole-arm planning scenes, for the planner's success-rate benchmark.

#include <cstdint>
#include <vector>

#include "urtrace/plan/obstacles.hpp"
#include "urtrace/robot/kinematics.hpp"

namespace urtrace {

struct ArmScene {
  Joints q_start = Joints::Zero(), q_goal = Joints::Zero();
  std::vector<Obstacle> obstacles;
};

/// `count` scenes for `robot`: start and goal flange positions drawn at 0.3-0.7 m from the base
/// axis and 0.1-0.5 m high, tool pointing down, solved on the elbow-up branch; one to three
/// obstacles (spheres, capsules, boxes) drawn around the segment between the two tool positions;
/// scenes whose start or goal configuration comes closer than 30 mm to an obstacle (the arm's
/// capsules) are drawn again. Portable: one seed gives the same scenes with any standard library.
std::vector<ArmScene> random_arm_scenes(const RobotModel& robot, std::uint64_t seed, int count);

}  // namespace urtrace
