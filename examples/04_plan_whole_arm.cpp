// Example 04: plan a collision-free joint path for the whole UR5 with a potential field.
//
// The built-in scene `ur5-whole-arm` (two obstacles between a start and a goal pose): every link's
// capsule is repelled, the flange attracted to the goal. The plan must reach the goal and keep the
// scene's margin, checked here again from the joint path with the arm's own clearance.

#include <algorithm>
#include <cstdio>

#include "urtrace/scenario/plan.hpp"

using namespace urtrace;

int main() {
  const Scenario scenario = load_scenario("ur5-whole-arm");
  PlanRequest request;
  request.mode = PlanMode::WholeArm;
  const PlanOutput out = plan(scenario, request);  // computed, nothing written
  const PlanResult& r = out.result;
  std::printf("%s: %zu configurations, tool path %.3f m, min clearance %.1f mm, %.2f ms\n",
              to_string(r.status), r.q.size(), r.length_m, r.min_clearance_m * 1e3,
              r.planning_s * 1e3);

  // the arm's clearance along the path, computed from geometry alone
  double worst = 1e9;
  for (const Joints& q : r.q)
    worst = std::min(worst, arm_clearance(robot_model(scenario.robot), q, scenario.plan.obstacles));
  std::printf("re-checked clearance %.1f mm (margin %.1f mm)\n", worst * 1e3,
              scenario.plan.descent.margin_m * 1e3);
  return r.status == PlanStatus::Reached && worst >= scenario.plan.descent.margin_m ? 0 : 1;
}
