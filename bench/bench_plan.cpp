// Planning benchmarks: time per path of the paper's planar APF and of the whole-arm planner, and
// the whole-arm planner's success rate, median time and median path length over 100 seeded random
// scenes (plan/random_scenes.hpp). A baseline in the same run: the straight joint-space path of
// each scene, checked with the same clearance function (how often no planning is needed at all).

#include <algorithm>
#include <vector>

#include <benchmark/benchmark.h>

#include "urtrace/plan/random_scenes.hpp"
#include "urtrace/scenario/plan.hpp"

namespace {

using namespace urtrace;

void BM_PlanPaperApf(benchmark::State& state) {
  const Scenario s = load_scenario("paper-apf");
  for (auto _ : state) {
    const PlanResult r =
        plan_point(s.plan.field, s.plan.descent, *s.plan.start_m, *s.plan.goal_m, s.plan.obstacles);
    benchmark::DoNotOptimize(r.length_m);
  }
}
BENCHMARK(BM_PlanPaperApf)->Unit(benchmark::kMicrosecond);

void BM_WholeArmRandomScenes(benchmark::State& state) {
  const RobotModel& robot = robot_model("ur5");
  const auto scenes = random_arm_scenes(robot, 2026, 100);
  const ArmPlanSettings arm = whole_arm_settings(load_scenario("ur5-whole-arm").plan);
  const FieldParameters& f = arm.field;
  const JointDescentSettings& d = arm.descent;
  std::vector<double> times, lengths;
  int ok = 0, straight_ok = 0;
  for (auto _ : state) {
    times.clear(), lengths.clear(), ok = 0, straight_ok = 0;
    for (const ArmScene& sc : scenes) {
      const PlanResult r = plan_whole_arm(robot, f, d, sc.q_start, sc.q_goal, sc.obstacles);
      times.push_back(r.planning_s);
      if (r.status == PlanStatus::Reached && r.min_clearance_m >= d.margin_m) {
        ++ok;
        lengths.push_back(r.length_m);
      }
      double c = INFINITY;
      for (int k = 0; k <= 100; ++k)
        c = std::min(
            c, arm_clearance(robot, Joints(sc.q_start + (sc.q_goal - sc.q_start) * (k / 100.0)),
                             sc.obstacles));
      straight_ok += c >= d.margin_m;
    }
  }
  std::sort(times.begin(), times.end());
  std::sort(lengths.begin(), lengths.end());
  state.counters["scenes"] = double(scenes.size());
  state.counters["success_rate"] = double(ok) / double(scenes.size());
  state.counters["straight_path_clear_rate"] = double(straight_ok) / double(scenes.size());
  state.counters["median_ms"] = 1e3 * times[times.size() / 2];
  state.counters["median_length_m"] = lengths.empty() ? 0.0 : lengths[lengths.size() / 2];
}
BENCHMARK(BM_WholeArmRandomScenes)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
