#pragma once
// `urtrace step`: joint step responses under PDC-PID and TDC-PID (the paper's Figs. 9-10).

#include <array>
#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "urtrace/metrics/step_response.hpp"
#include "urtrace/scenario/scenario.hpp"
#include "urtrace/sim/reference.hpp"

namespace urtrace {

/// The paper's two step targets (§3, Figs. 9-10) [deg]: 1 or 2.
Joints paper_step_target_deg(int configuration);

/// The documented start of the step responses: UR's upright pose (0, -90, 0, -90, 0, 0) deg.
Joints step_start_deg();

struct StepRun {
  ControllerKind controller = ControllerKind::Pdc;
  StepShape shape = StepShape::Ramp;
  Joints target = Joints::Zero();  ///< the target run [rad] (a true step's is scaled down)
  int master = 0;                  ///< the PDC master (0-based)
  double arrival_s = 0;            ///< when the reference reaches the target
  RolloutResult result;
  RolloutLog log;
  std::array<StepFigures, 6> figures{};
};

/// The target of a true step the robot can take from `start` towards `target` under every one of
/// `gains`: each joint's move is cut to the amplitude A at which a PD on its inertia (MuJoCo's mass
/// matrix at `start`) keeps (kp + kd·ω_n)·A within half its torque limit and A·ω_n within half
/// its speed limit, ω_n = √(kp/I).
Joints true_step_target(const RobotModel& robot, const mjModel& plant, const Joints& start,
                        const Joints& target, const std::vector<Gains>& gains);

/// One step response per controller in `controllers`, with the scenario's robot, plant, gains,
/// controller options and PDC master (kAutoMaster: the joint that moves most), from `start`
/// towards `target` [rad] (a true step's target cut by true_step_target()).
std::vector<StepRun> run_step_responses(const Scenario& scenario, const Joints& start,
                                        const Joints& target, StepShape shape, double duration_s,
                                        const std::vector<ControllerKind>& controllers);

/// summary.json of a set of step responses (all of one start, target and shape).
nlohmann::json step_summary(const Scenario& scenario, const Joints& start,
                            const std::vector<StepRun>& runs);

/// Writes a step run's directory: step_<controller>.csv of each run, then summary.json (the
/// run-directory contract, io/run_directory.hpp).
void write_step(const std::filesystem::path& dir, const Scenario& scenario, const Joints& start,
                const std::vector<StepRun>& runs);

}  // namespace urtrace
