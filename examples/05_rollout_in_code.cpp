// Example 05: a model, a contour and a rollout built in code, without a scenario.
//
// Only urtrace's core (robot, path, control, sim: `find_package(urtrace COMPONENTS core)` and
// urtrace::core): the UR5's MuJoCo plant from its parameter table, the paper's circle (radius
// 0.4 m about (0.1, 0, 0.3) m, one turn in 9 s, the tool pointing down), its joint reference by
// closed-form IK, and one PDC-PID rollout with the base as master. It checks the rollout's
// contour error against the log's own flange positions, measured from the circle here.

#include <cmath>
#include <cstdio>
#include <numbers>

#include "urtrace/control/controllers.hpp"
#include "urtrace/path/contour.hpp"
#include "urtrace/robot/kinematics.hpp"
#include "urtrace/robot/mjcf.hpp"
#include "urtrace/sim/reference.hpp"
#include "urtrace/sim/rollout.hpp"

using namespace urtrace;

int main() {
  TrackingModel model;
  model.robot = &robot_model("ur5");
  model.model = load_robot(*model.robot);  // 1 kHz, Euler, 0.1 kg m^2 armature
  const Vec3 center(0.1, 0, 0.3);
  model.contour = make_circle(center, 0.4, Vec3::UnitZ(), 0, true);

  ContourReferenceSpec spec;
  spec.contour = &model.contour;
  spec.duration_s = 9;
  spec.tool_rotation = rotation_from_rpy(Vec3(std::numbers::pi, 0, 0));
  spec.master = 0;  // the base joint leads (0-based)
  model.reference = make_contour_reference(*model.robot, *model.model, spec);
  model.controller = ControllerKind::Pdc;

  Gains gains;
  gains.kp << 10000, 10000, 10000, 2000, 2000, 2000;
  gains.kd << 300, 100, 100, 20, 20, 20;
  gains.ki << 5000, 5000, 5000, 1000, 1000, 1000;
  const auto controller = make_controller(ControllerKind::Pdc, *model.robot, model.reference, gains,
                                          ControllerOptions{});

  const RolloutSettings settings;
  RolloutLog log;
  log.reserve(rollout_steps(model.reference, settings));
  const MjDataPtr data = make_data(*model.model);
  const RolloutResult r = rollout(model, *data, *controller, settings, &log);
  std::printf("%s after %d steps: ec_max %.2f um, IAE %.3g m s\n", to_string(r.status),
              r.metrics.steps, r.metrics.ec_max_m * 1e6, r.metrics.iae);

  // the largest distance of the logged flange from the circle, computed here from its geometry
  double worst = 0;
  for (int i = 0; i < log.rows; ++i) {
    const Vec3 d = log.point(i, LogColumn::Tool) - center;
    worst = std::max(worst, std::hypot(std::hypot(d.x(), d.y()) - 0.4, d.z()));
  }
  std::printf("largest distance of the flange from the circle: %.2f um\n", worst * 1e6);

  const bool ok = r.status == RolloutStatus::Completed && r.metrics.ec_max_m < 1e-4 &&
                  std::abs(worst - r.metrics.ec_max_m) < 1e-9;
  return ok ? 0 : 1;
}
