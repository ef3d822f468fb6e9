#include "urtrace/scenario/step.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/io/json.hpp"
#include "urtrace/io/run_directory.hpp"
#include "urtrace/scenario/track.hpp"
#include "urtrace/sim/reference.hpp"

namespace urtrace {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

nlohmann::json maybe(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

}  // namespace

Joints paper_step_target_deg(int configuration) {
  Joints q;
  if (configuration == 1)
    q << -80, -45, -55, -80, 260, -94;
  else if (configuration == 2)
    q << 35, -105, -75, 90, -125, 110;
  else
    throw_bad_input("--config: the paper has step configurations 1 and 2, got " +
                    std::to_string(configuration));
  return q;
}

Joints step_start_deg() {
  Joints q;
  q << 0, -90, 0, -90, 0, 0;
  return q;
}

Joints true_step_target(const RobotModel& robot, const mjModel& plant, const Joints& start,
                        const Joints& target, const std::vector<Gains>& gains) {
  // the joint inertias at the start pose, armature included
  const MjDataPtr d = make_data(plant);
  for (int j = 0; j < 6; ++j) d->qpos[j] = start[j];
  mj_forward(&plant, d.get());
  std::vector<mjtNum> M(std::size_t(plant.nv) * plant.nv);
  mj_fullM(&plant, M.data(), d->qM);
  Joints out = start;
  for (int j = 0; j < 6; ++j) {
    const double inertia = M[std::size_t(j) * plant.nv + j];
    // a PD on a joint of this inertia: a step of A has the torque kp·A at once and a speed below
    // A·ω_n (ω_n = √(kp/I)) throughout, so its torque stays below (kp + kd·ω_n)·A; keep that
    // within half the torque limit (the rest for gravity and coupling) and A·ω_n within half the
    // speed limit
    double amplitude = INFINITY;
    for (const Gains& g : gains) {
      const double wn = std::sqrt(g.kp[j] / inertia);
      amplitude = std::min(amplitude, 0.5 * robot.torque_max[j] / (g.kp[j] + g.kd[j] * wn));
      if (wn > 0) amplitude = std::min(amplitude, 0.5 * robot.speed_max[j] / wn);
    }
    const double delta = target[j] - start[j];
    out[j] = start[j] + std::copysign(std::min(std::abs(delta), amplitude), delta);
  }
  return out;
}

std::vector<StepRun> run_step_responses(const Scenario& s, const Joints& start,
                                        const Joints& requested, StepShape shape, double duration_s,
                                        const std::vector<ControllerKind>& controllers) {
  const RobotModel& robot = robot_model(s.robot);
  for (int j = 0; j < 6; ++j)
    for (double v : {start[j], requested[j]})
      if (v < robot.q_min[j] || v > robot.q_max[j])
        throw_infeasible("step: joint " + std::to_string(j + 1) + " value " +
                         std::to_string(v / kDeg) + " deg lies outside its limits");
  if (!(duration_s > 0) || !std::isfinite(duration_s))
    throw_bad_setting("duration_s",
                      "duration_s must be positive and finite, got " + format_number(duration_s));
  if (duration_s / s.plant.timestep_s + 1 > double(kMaxSamples))
    throw_bad_setting("duration_s", "duration_s: " + format_number(duration_s) + " s at " +
                                        format_number(1 / s.plant.timestep_s) +
                                        " Hz is more than " + std::to_string(kMaxSamples) +
                                        " samples (ten minutes at 1 kHz), the most urtrace holds");
  const MjModelPtr model = load_robot(robot, s.plant);
  std::vector<Gains> gains;
  for (ControllerKind kind : controllers)
    gains.push_back(
        scenario_gains(s, kind, "add one to the scenario (step takes its gains from it)"));
  const Joints target = shape == StepShape::Step
                            ? true_step_target(robot, *model, start, requested, gains)
                            : requested;
  const Reference ref = make_step_reference(robot, *model, start, target, s.master_joint, shape,
                                            duration_s, s.plant.timestep_s);
  const int arrival = ref.segments.front().end_sample;
  RolloutSettings settings = s.rollout;
  settings.settle_s = 0;
  // a step starts far from its target and saturates the torques: only a runaway is divergence
  settings.divergence_error_rad = 4 * std::numbers::pi;
  settings.divergence_speed_factor = 100;

  std::vector<StepRun> runs;
  for (std::size_t c = 0; c < controllers.size(); ++c) {
    StepRun run;
    run.controller = controllers[c];
    run.shape = shape;
    run.target = target;
    run.master = ref.segments.front().master;
    run.arrival_s = arrival * ref.dt_s;
    const MjDataPtr data = make_data(*model);
    auto controller = make_controller(run.controller, robot, ref, gains[c], s.controller_options);
    run.log.reserve(rollout_steps(ref, settings));
    run.result = rollout(*model, *data, robot, ref, nullptr, *controller, settings, &run.log);
    std::vector<double> y(run.log.rows), y_ref(run.log.rows);
    for (int j = 0; j < 6; ++j) {
      for (int r = 0; r < run.log.rows; ++r)
        y[r] = run.log.at(r, LogColumn::Q, j), y_ref[r] = run.log.at(r, LogColumn::QDesired, j);
      run.figures[j] = step_figures(y, y_ref, ref.dt_s, start[j], target[j], arrival);
      const int tail = std::max(0, run.log.rows - static_cast<int>(std::lround(0.2 / ref.dt_s)));
      for (int r = tail; r < run.log.rows; ++r)
        run.figures[j].residual_speed_rad_s = std::max(run.figures[j].residual_speed_rad_s,
                                                       std::abs(run.log.at(r, LogColumn::Dq, j)));
    }
    runs.push_back(std::move(run));
  }
  return runs;
}

nlohmann::json step_summary(const Scenario& s, const Joints& start,
                            const std::vector<StepRun>& runs) {
  nlohmann::json j;
  j["scenario"] = s.name;
  j["robot"] = s.robot;
  j["start_deg"] = nlohmann::json::array();
  j["target_deg"] = nlohmann::json::array();
  const StepRun& first = runs.front();
  for (int i = 0; i < 6; ++i) {
    j["start_deg"].push_back(start[i] / kDeg);
    j["target_deg"].push_back(first.target[i] / kDeg);
  }
  j["shape"] = to_string(first.shape);
  j["arrival_s"] = first.arrival_s;
  j["pdc_master_joint"] = first.master + 1;
  j["settling_band"] = 0.02;
  j["definitions"] = {
      {"overshoot_pct", "largest excursion past the target, % of the step"},
      {"peak_error_rad", "max |reference - joint| until the reference arrives"},
      {"settling_time_s", "from the reference's arrival until the joint stays within the band"},
      {"rise_time_s", "10 % to 90 % of the step (true steps only: a ramp's is the reference's)"},
      {"residual_speed_rad_s", "max |joint speed| over the last 0.2 s: above 0, it still moves"}};
  for (const StepRun& r : runs) {
    nlohmann::json c;
    c["status"] = to_string(r.result.status);
    if (!r.result.detail.empty()) c["detail"] = r.result.detail;
    c["gains"] = scenario_gains(s, r.controller, "add one to the scenario");
    nlohmann::json joints = nlohmann::json::array();
    for (int i = 0; i < 6; ++i) {
      const StepFigures& f = r.figures[i];
      joints.push_back(
          {{"joint", i + 1},
           {"step_rad", f.step_rad},
           {"overshoot_pct", f.overshoot_pct},
           {"peak_error_rad", f.peak_error_rad},
           {"settling_time_s", maybe(f.settling_time_s)},
           {"rise_time_s", r.shape == StepShape::Step ? maybe(f.rise_time_s) : nlohmann::json()},
           {"final_error_rad", f.final_error_rad},
           {"residual_speed_rad_s", f.residual_speed_rad_s}});
    }
    c["joints"] = joints;
    c["tau_mean_abs_Nm"] = json_array(r.result.metrics.tau_mean_abs_Nm);
    j[to_string(r.controller)] = c;
  }
  return j;
}

void write_step(const std::filesystem::path& dir, const Scenario& scenario, const Joints& start,
                const std::vector<StepRun>& runs) {
  std::vector<RunFile> files;
  for (const StepRun& r : runs)
    files.push_back({"step_" + std::string(to_string(r.controller)) + ".csv", log_csv(r.log)});
  write_run_files(dir, RunKind::Step, files, step_summary(scenario, start, runs));
}

}  // namespace urtrace
