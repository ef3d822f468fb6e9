// The whole-arm APF planner against OMPL's RRTConnect (Debian's libompl-dev 1.5.2) on the same 100
// seeded random scenes, with the same validity test: every capsule of the arm at least the margin
// from every obstacle (urtrace's arm_clearance). RRTConnect's path is simplified and interpolated
// by OMPL; both paths are then measured the same way (tool path length, smallest clearance on a
// dense re-check), and both planners get the same time budget per scene.

#include <algorithm>
#include <chrono>
#include <vector>

#include <benchmark/benchmark.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "urtrace/plan/random_scenes.hpp"
#include "urtrace/scenario/plan.hpp"

namespace {

using namespace urtrace;
namespace ob = ompl::base;
namespace og = ompl::geometric;
using Clock = std::chrono::steady_clock;

struct Measured {
  bool ok = false;
  double seconds = 0, length_m = 0, clearance_m = 0;
};

// tool path length and the smallest clearance, re-checked every 0.01 rad along the joint path
Measured measure(const RobotModel& robot, const std::vector<Joints>& path,
                 const std::vector<Obstacle>& obstacles) {
  Measured m;
  m.clearance_m = INFINITY;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const int n = std::max(1, int(std::ceil((path[i + 1] - path[i]).norm() / 0.01)));
    for (int k = 0; k < n; ++k) {
      const Joints a = path[i] + (path[i + 1] - path[i]) * (double(k) / n);
      const Joints b = path[i] + (path[i + 1] - path[i]) * (double(k + 1) / n);
      m.length_m += (forward_kinematics(robot, b).p - forward_kinematics(robot, a).p).norm();
      m.clearance_m = std::min(m.clearance_m, arm_clearance(robot, a, obstacles));
    }
  }
  if (!path.empty())
    m.clearance_m = std::min(m.clearance_m, arm_clearance(robot, path.back(), obstacles));
  return m;
}

Measured rrt_connect(const RobotModel& robot, const ArmScene& sc, double margin, double budget_s) {
  auto space = std::make_shared<ob::RealVectorStateSpace>(6);
  ob::RealVectorBounds bounds(6);
  for (int j = 0; j < 6; ++j) bounds.setLow(j, robot.q_min[j]), bounds.setHigh(j, robot.q_max[j]);
  space->setBounds(bounds);
  og::SimpleSetup ss(space);
  ss.setStateValidityChecker([&](const ob::State* s) {
    const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    return arm_clearance(robot, Eigen::Map<const Joints>(v), sc.obstacles) >= margin;
  });
  // collision checks every 0.2 % of the space's extent (about 0.06 rad)
  ss.getSpaceInformation()->setStateValidityCheckingResolution(0.002);
  ob::ScopedState<> start(space), goal(space);
  for (int j = 0; j < 6; ++j) start[j] = sc.q_start[j], goal[j] = sc.q_goal[j];
  ss.setStartAndGoalStates(start, goal);
  ss.setPlanner(std::make_shared<og::RRTConnect>(ss.getSpaceInformation()));
  const auto t0 = Clock::now();
  const ob::PlannerStatus status = ss.solve(budget_s);
  Measured m;
  if (status == ob::PlannerStatus::EXACT_SOLUTION) {
    ss.simplifySolution();
    og::PathGeometric& path = ss.getSolutionPath();
    path.interpolate();
    m.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    std::vector<Joints> q;
    for (const ob::State* s : path.getStates())
      q.push_back(Eigen::Map<const Joints>(s->as<ob::RealVectorStateSpace::StateType>()->values));
    m = Measured{true, m.seconds, 0, 0};
    const Measured g = measure(robot, q, sc.obstacles);
    m.length_m = g.length_m, m.clearance_m = g.clearance_m;
  } else {
    m.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  }
  return m;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void BM_WholeArmApfAgainstRrtConnect(benchmark::State& state) {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(2026);
  const RobotModel& robot = robot_model("ur5");
  const auto scenes = random_arm_scenes(robot, 2026, 100);
  const ArmPlanSettings arm = whole_arm_settings(load_scenario("ur5-whole-arm").plan);
  const FieldParameters& f = arm.field;
  const JointDescentSettings& d = arm.descent;
  const double margin = d.margin_m, budget = 1.0;
  std::vector<double> apf_t, apf_l, apf_c, rrt_t, rrt_l, rrt_c;
  int apf_ok = 0, rrt_ok = 0, apf_shorter = 0, both = 0;
  for (auto _ : state) {
    for (const ArmScene& sc : scenes) {
      const PlanResult a = plan_whole_arm(robot, f, d, sc.q_start, sc.q_goal, sc.obstacles);
      const Measured am = measure(robot, a.q, sc.obstacles);
      const bool a_ok = a.status == PlanStatus::Reached && am.clearance_m >= margin;
      const Measured r = rrt_connect(robot, sc, margin, budget);
      const bool r_ok = r.ok && r.clearance_m >= margin - 1e-3;
      apf_t.push_back(a.planning_s), rrt_t.push_back(r.seconds);
      if (a_ok) ++apf_ok, apf_l.push_back(am.length_m), apf_c.push_back(am.clearance_m);
      if (r_ok) ++rrt_ok, rrt_l.push_back(r.length_m), rrt_c.push_back(r.clearance_m);
      if (a_ok && r_ok) ++both, apf_shorter += am.length_m < r.length_m;
    }
  }
  const double n = double(scenes.size());
  state.counters["apf_success"] = apf_ok / n;
  state.counters["rrt_success"] = rrt_ok / n;
  state.counters["apf_median_ms"] = 1e3 * median(apf_t);
  state.counters["rrt_median_ms"] = 1e3 * median(rrt_t);
  state.counters["apf_median_length_m"] = median(apf_l);
  state.counters["rrt_median_length_m"] = median(rrt_l);
  state.counters["apf_median_clearance_m"] = median(apf_c);
  state.counters["rrt_median_clearance_m"] = median(rrt_c);
  state.counters["apf_shorter_share"] = both ? double(apf_shorter) / both : 0.0;
}
BENCHMARK(BM_WholeArmApfAgainstRrtConnect)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
