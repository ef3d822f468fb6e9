#include "urtrace/scenario/track.hpp"

#include <chrono>

#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/io/json.hpp"
#include "urtrace/io/run_directory.hpp"
#include "urtrace/version.hpp"

namespace urtrace {

TrackResult track(const Scenario& s, const TrackRequest& request) {
  return track(s, prepare_track(s, request.controller.value_or(s.controller)), request);
}

TrackResult track(const Scenario& s, const TrackingModel& prepared, const TrackRequest& request) {
  const ControllerKind kind = prepared.controller;
  TrackResult r;
  r.gains = request.gains ? *request.gains : scenario_gains(s, kind);
  r.gains_source = request.gains ? request.gains_source
                                 : "scenario [gains." + std::string(to_string(kind)) + "]";
  r.run = run_track(prepared, s, r.gains, true);
  r.summary = track_summary(s, prepared, r.gains, r.gains_source, r.run);
  return r;
}

void write_track(const std::filesystem::path& dir, const TrackResult& r) {
  write_run_files(dir, RunKind::Track, {{"log.csv", log_csv(r.run.log)}}, r.summary);
}

nlohmann::json masters_json(const Reference& ref) {
  nlohmann::json list = nlohmann::json::array();
  int start = 0;
  for (const MasterSegment& seg : ref.segments) {
    list.push_back({{"joint", seg.master + 1},
                    {"direction", seg.direction > 0 ? "rising" : "falling"},
                    {"from_t_s", start * ref.dt_s},
                    {"to_t_s", seg.end_sample * ref.dt_s},
                    {"from_q_rad", ref.path_q[seg.first][seg.master]},
                    {"to_q_rad", ref.path_q[seg.last][seg.master]}});
    start = seg.end_sample;
  }
  return list;
}

TrackingModel prepare_track(const Scenario& scenario, ControllerKind controller) {
  if (!scenario.has_contour)
    throw_bad_input("scenario '" + scenario.name + "' has no [contour] table to track");
  TrackingModel p;
  p.robot = &robot_model(scenario.robot);
  p.model = load_robot(*p.robot, scenario.plant);
  p.contour = scenario.contour.build();
  p.controller = controller;
  ContourReferenceSpec spec;
  spec.contour = &p.contour;
  spec.duration_s = scenario.contour.duration_s;
  spec.tool_rotation = scenario.tool_rotation;
  spec.start_q = scenario.start_q;
  spec.master = scenario.master_joint;
  spec.dt_s = scenario.plant.timestep_s;
  p.reference = make_contour_reference(*p.robot, *p.model, spec);
  if (controller == ControllerKind::Pdc) require_position_domain(p.reference);
  return p;
}

Gains scenario_gains(const Scenario& scenario, ControllerKind controller, const char* remedy) {
  const auto it = scenario.gains.find(controller);
  if (it == scenario.gains.end())
    throw_bad_input("scenario '" + scenario.name + "' has no [gains." + to_string(controller) +
                    "] table: " + remedy);
  return it->second;
}

TrackRun run_track(const TrackingModel& p, const Scenario& scenario, const Gains& gains,
                   bool with_log) {
  TrackRun run;
  const MjDataPtr data = make_data(*p.model);
  auto controller =
      make_controller(p.controller, *p.robot, p.reference, gains, scenario.controller_options);
  if (with_log) run.log.reserve(rollout_steps(p.reference, scenario.rollout));
  const auto start = std::chrono::steady_clock::now();
  run.result = rollout(p, *data, *controller, scenario.rollout, with_log ? &run.log : nullptr);
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

nlohmann::json track_summary(const Scenario& s, const TrackingModel& p, const Gains& gains,
                             const std::string& gains_source, const TrackRun& run) {
  nlohmann::json j;
  j["status"] = to_string(run.result.status);
  if (!run.result.detail.empty()) j["detail"] = run.result.detail;
  j["controller"] = to_string(p.controller);
  j["gains"] = gains;
  j["gains_source"] = gains_source;
  j["metrics"] = run.result.metrics;
  j["end_time_s"] = run.result.end_time_s;
  j["scenario"] = {{"name", s.name},
                   {"source", s.source},
                   {"text_fnv1a64", text_fnv1a64(s.text)},
                   {"description", s.description},
                   {"placement", s.placement},
                   {"robot", s.robot},
                   {"contour", s.contour},
                   {"contour_length_m", p.contour.length_m()},
                   {"tool_rpy_rad", json_array(s.tool_rpy_rad)},
                   {"frame", "base (DH frame 0)"}};
  if (s.source != "built-in") j["scenario"]["path"] = scenario_path(s);
  double peak = 0;
  for (const auto& dq : p.reference.dq) peak = std::max(peak, dq.cwiseAbs().maxCoeff());
  j["reference"] = {{"samples", p.reference.samples()},
                    {"duration_s", p.reference.duration_s()},
                    {"timing_law", "quintic"},
                    {"start_q_rad", json_array(p.reference.q.front())},
                    {"joint_speed_peak_rad_s", peak}};
  nlohmann::json settings = s.plant;
  settings.update(nlohmann::json(s.controller_options));
  settings.update(nlohmann::json(s.rollout));
  settings["rate_hz"] = 1.0 / s.plant.timestep_s;
  settings["torque_limits_Nm"] = json_array(p.robot->torque_max);
  settings["master_joint"] =
      s.master_joint == kAutoMaster ? nlohmann::json("auto") : nlohmann::json(s.master_joint + 1);
  j["settings"] = settings;
  if (p.controller == ControllerKind::Pdc) j["masters"] = masters_json(p.reference);
  j["timing"] = {{"wall_s", run.wall_s},
                 {"us_per_step",
                  run.result.metrics.steps ? 1e6 * run.wall_s / run.result.metrics.steps : 0.0}};
  j["urtrace_version"] = URTRACE_VERSION;
  j["mujoco_version"] = mj_version();
  return j;
}

std::string log_csv(const RolloutLog& log) {
  const auto& cols = log_columns();
  std::string out;
  out.reserve(std::size_t(log.rows + 1) * cols.size() * 14);
  for (std::size_t c = 0; c < cols.size(); ++c) out += (c ? "," : "") + cols[c];
  out += "\n";
  for (int r = 0; r < log.rows; ++r) {
    const double* row = log.row(r);
    for (std::size_t c = 0; c < cols.size(); ++c) {
      if (c) out += ',';
      append_double(out, row[c]);
    }
    out += '\n';
  }
  return out;
}

}  // namespace urtrace
