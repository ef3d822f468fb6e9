// Example 02: track the paper's circle under position-domain PID (PDC-PID).
//
// A built-in scenario, tracked once in memory: nothing is written and nothing printed by the
// library. The run must complete with a contour error below 0.1 mm, and the circle run the other
// way round (the base master falling instead of rising) must track as closely.

#include <cstdio>

#include "urtrace/scenario/track.hpp"

using namespace urtrace;

int main() {
  // the paper's circle placed in reach: one turn of radius 0.4 m in 9 s, the base as master
  Scenario scenario = load_scenario("paper-circular");

  // one rollout on MuJoCo at 1 kHz with the scenario's own PDC gains
  TrackRequest request;
  request.controller = ControllerKind::Pdc;
  const TrackResult ccw = track(scenario, request);
  const Metrics& m = ccw.run.result.metrics;
  std::printf("counter-clockwise: %s, ec_max %.1f um, ec_mean %.1f um, IAE %.3g m s\n",
              to_string(ccw.run.result.status), m.ec_max_m * 1e6, m.ec_mean_m * 1e6, m.iae);

  // the same circle clockwise: the master falls
  scenario.contour.ccw = false;
  const TrackResult cw = track(scenario, request);
  std::printf("clockwise:         %s, ec_max %.1f um\n", to_string(cw.run.result.status),
              cw.run.result.metrics.ec_max_m * 1e6);

  // the summary a `urtrace track` run directory would hold, without the files
  std::printf("masters: %s\n", ccw.summary["masters"].dump().c_str());

  const bool ok = ccw.run.result.status == RolloutStatus::Completed &&
                  cw.run.result.status == RolloutStatus::Completed && m.ec_max_m < 1e-4 &&
                  cw.run.result.metrics.ec_max_m < 1.2 * m.ec_max_m;
  return ok ? 0 : 1;
}
