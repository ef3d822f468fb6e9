#include "urtrace/plan/random_scenes.hpp"

#include <cmath>
#include <numbers>

#include "../tune/random.hpp"
#include "urtrace/plan/potential_field.hpp"

namespace urtrace {

std::vector<ArmScene> random_arm_scenes(const RobotModel& robot, std::uint64_t seed, int count) {
  // portable draws (tune/random.hpp): the scenes of a seed are the same with any standard library
  tune::Engine rng(seed);
  auto u = [](tune::Engine& e) { return tune::uniform01(e); };
  // three uniforms in a fixed order (a constructor's arguments are evaluated in any order)
  auto u3 = [&](double lo, double span) {
    const double x = lo + span * u(rng), y = lo + span * u(rng), z = lo + span * u(rng);
    return Vec3(x, y, z);
  };
  const Mat3 down = rotation_from_rpy(Vec3(std::numbers::pi, 0, 0));
  auto tool_point = [&] {
    const double r = 0.3 + 0.4 * u(rng), a = 2 * std::numbers::pi * u(rng);
    return Vec3(r * std::cos(a), r * std::sin(a), 0.1 + 0.4 * u(rng));
  };
  auto solve = [&](const Vec3& p, const Joints& seed_q, Joints& q) {
    IkOptions o;
    o.seed = seed_q;
    const IkResult ik = inverse_kinematics(robot, {p, down}, o);
    for (const IkSolution& s : ik)
      if (s.branch.elbow_up && s.within_limits) {
        q = s.q;
        return true;
      }
    return false;
  };
  std::vector<ArmScene> scenes;
  while (int(scenes.size()) < count) {
    ArmScene sc;
    const Vec3 a = tool_point(), b = tool_point();
    if ((a - b).norm() < 0.2) continue;
    if (!solve(a, default_seed(a), sc.q_start) || !solve(b, sc.q_start, sc.q_goal)) continue;
    const int n = 1 + int(tune::uniform_index(rng, 3));
    for (int i = 0; i < n; ++i) {
      Obstacle o;
      o.name = "o" + std::to_string(i + 1);
      const double along = u(rng), dx = u(rng) - 0.5, dy = u(rng) - 0.5, dz = 0.4 * u(rng);
      const Vec3 c = a + along * (b - a) + 0.3 * Vec3(dx, dy, dz);
      const std::size_t kind = tune::uniform_index(rng, 3);
      if (kind == 0) {
        o.type = ObstacleType::Sphere, o.center_m = c, o.radius_m = 0.03 + 0.05 * u(rng);
      } else if (kind == 1) {
        o.type = ObstacleType::Capsule, o.radius_m = 0.02 + 0.03 * u(rng);
        const Vec3 axis = u3(-0.5, 1).normalized();
        const Vec3 d = axis * (0.05 + 0.1 * u(rng));
        o.from_m = c - d, o.to_m = c + d;
      } else {
        o.type = ObstacleType::Box, o.center_m = c;
        o.half_extents_m = u3(0.02, 0.05);
      }
      sc.obstacles.push_back(o);
    }
    if (arm_clearance(robot, sc.q_start, sc.obstacles) < 0.03 ||
        arm_clearance(robot, sc.q_goal, sc.obstacles) < 0.03)
      continue;
    scenes.push_back(sc);
  }
  return scenes;
}

}  // namespace urtrace
