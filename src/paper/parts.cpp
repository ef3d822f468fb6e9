// `urtrace paper`: the parts of the study — every tuning, track, plan and step response the
// paper's tables and figures need, as ordinary run directories under DIR/parts/ — and the figures
// a part records beyond its run's summary (clearances, deviations, bending energy).

#include <algorithm>
#include <cmath>
#include <numbers>

#include "../tune/random.hpp"
#include "internal.hpp"
#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/io/json.hpp"
#include "urtrace/metrics/statistics.hpp"
#include "urtrace/plan/potential_field.hpp"
#include "urtrace/robot/kinematics.hpp"
#include "urtrace/scenario/plan.hpp"
#include "urtrace/scenario/step.hpp"
#include "urtrace/scenario/track.hpp"
#include "urtrace/scenario/tuning.hpp"
#include "urtrace/sim/rollout.hpp"
#include "urtrace/tune/problem.hpp"

namespace urtrace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::vector<std::string>& paper_compared_tuners() {
  // the paper's DE, reference [8]'s PSO and GA (pagmo2's), and urtrace's strongest (README)
  static const std::vector<std::string> names{"de", "pagmo-pso", "pagmo-sga", "lshade"};
  return names;
}

namespace paper {

// ---- scenario texts -------------------------------------------------------------------------

std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  if (at == std::string::npos)
    throw Error(ErrorKind::Internal, "paper study: scenario text lacks '" + from + "'");
  return text.replace(at, from.size(), to);
}

namespace {

std::string toml_list(const Joints& v) {
  std::string s = "[";
  for (int j = 0; j < 6; ++j) s += (j ? ", " : "") + format_double(v[j]);
  return s + "]";
}

// the built-in scenario's text with its [gains.<kind>] table's three lines replaced
std::string with_gains(const std::string& text, const char* kind, const Gains& g) {
  const std::string header = std::string("[gains.") + kind + "]\n";
  std::size_t at = text.find(header);
  if (at == std::string::npos)
    throw Error(ErrorKind::Internal, "paper study: scenario text lacks " + header);
  at += header.size();
  std::size_t end = at;
  for (int line = 0; line < 3; ++line) end = text.find('\n', end) + 1;
  return text.substr(0, at) + "kp = " + toml_list(g.kp) + "\nkd = " + toml_list(g.kd) +
         "\nki = " + toml_list(g.ki) + "\n" + text.substr(end);
}

double bending_energy(const std::vector<Vec3>& p, double* turning_max_per_m) {
  // ∫κ² ds ≈ Σ θ_i² / Δs_i over the vertices (θ the turning angle, Δs the mean adjacent length)
  double e = 0, kmax = 0;
  for (std::size_t i = 1; i + 1 < p.size(); ++i) {
    const Vec3 a = p[i] - p[i - 1], b = p[i + 1] - p[i];
    const double la = a.norm(), lb = b.norm();
    if (la < 1e-12 || lb < 1e-12) continue;
    const double theta = std::acos(std::clamp(a.dot(b) / (la * lb), -1.0, 1.0));
    const double ds = (la + lb) / 2;
    e += theta * theta / ds;
    kmax = std::max(kmax, theta / ds);
  }
  if (turning_max_per_m) *turning_max_per_m = kmax;
  return e;
}

constexpr double kDeg = std::numbers::pi / 180;

}  // namespace

// ---- the parts ------------------------------------------------------------------------------

const char* to_string(PartKind kind) {
  switch (kind) {
    case PartKind::Tune:
      return "tune";
    case PartKind::Track:
      return "track";
    case PartKind::Plan:
      return "plan";
    case PartKind::Step:
      return "step";
    case PartKind::Zn:
      return "zn";
  }
  return "?";
}

namespace {

// rollout steps of one evaluation of the paper contours (2 s or 9 s, +0.5 s settle, 1 kHz)
constexpr double kLinearSteps = 2500, kCircularSteps = 9500;

// a part's tuning: on one thread, checkpointed in its directory, resumed from it
tune::TuningRequest part_tuning(const tune::AlgorithmSettings& a, const fs::path& dir,
                                PartRun& pr) {
  tune::TuningRequest t;
  t.settings = a;
  t.threads = 1;  // parts run side by side, one core each
  t.checkpoint = dir / "checkpoint.json";
  t.resume = fs::exists(t.checkpoint);
  t.stop = pr.stop;
  const long budget = a.budget();
  t.on_progress = [&pr, budget](const tune::Progress& p) {
    if (pr.progress) pr.progress(double(p.record.evaluations) / double(budget));
  };
  return t;
}

// `write`: into the part's scenario.toml (a rank that helps another's part writes nothing)
Scenario scenario_in(const fs::path& dir, const std::string& builtin, const std::string& text,
                     bool write = true) {
  if (text.empty()) return load_scenario(builtin);
  if (write) {
    ensure_directory(dir);
    write_file_atomic(dir / "scenario.toml", text);
  }
  return parse_scenario(text, (dir / "scenario.toml").string());
}

}  // namespace

/// A gain tuning of `scenario` (or of `text`, written to the part's scenario.toml).
Part tune_part(const std::string& name, const std::string& scenario, const std::string& text,
               Fitness fitness, const std::string& algorithm, ControllerKind controller, int seed,
               const PaperBudget& b, double rollout_steps) {
  Part p;
  p.name = name, p.kind = PartKind::Tune;
  tune::AlgorithmSettings a;
  a.algorithm = algorithm, a.np = b.np, a.generations = b.generations, a.seed = seed;
  p.cost = rollout_steps * double(a.budget());
  // pagmo's algorithms evaluate one candidate at a time: nothing to share
  p.batch = algorithm.rfind("pagmo-", 0) == 0 ? 0 : b.np;
  const std::string source = text.empty() ? scenario : "parts/" + name + "/scenario.toml";
  p.command = "urtrace tune " + source + " --fitness " + to_string(fitness) + " --algorithm " +
              algorithm + " --np " + std::to_string(b.np) + " --generations " +
              std::to_string(b.generations) + " --seed " + std::to_string(seed) + " --controller " +
              to_string(controller) + " --threads 1 --out parts/" + name;
  p.run = [=](const fs::path& dir, const fs::path&, PartRun& pr) -> json {
    const Scenario s = scenario_in(dir, scenario, text, !pr.helping());
    GainTuningRequest r = gain_tuning_request(s, algorithm, controller);
    r.fitness = fitness;
    tune::AlgorithmSettings settings = r.tuning.settings;  // the scenario's cr and f
    settings.np = a.np, settings.generations = a.generations, settings.seed = a.seed;
    r.tuning = part_tuning(settings, dir, pr);
    r.tuning.team = pr.team;
    const GainTuningResult out = tune_gains(s, r);
    if (out.tuning.worker) return json::object();  // served the leader's batches
    write_tuning(dir, out, controller);
    if (out.interrupted()) pr.interrupted = true;
    return json::object();
  };
  return p;
}

namespace {

json whole_arm_clearance(const RobotModel& robot, const RolloutLog& log,
                         const std::vector<Obstacle>& obstacles) {
  double c = INFINITY, t_at = 0;
  for (int r = 0; r < log.rows; ++r) {
    const double d = arm_clearance(robot, log.joints(r, LogColumn::Q), obstacles);
    if (d < c) c = d, t_at = log.at(r, LogColumn::Time);
  }
  return {{"min_clearance_m", c}, {"at_s", t_at}};
}

// deviation of the flange (log x_m y_m z_m) from `contour`: over the whole run, and over the
// samples whose angle about the circle's centre lies in [arc_start_rad, arc_end_rad]
json deviation_from(const Contour& contour, const Vec3& center, double arc_start_rad,
                    double arc_end_rad, const std::vector<Vec3>& points) {
  double max_all = 0, sum_all = 0, max_arc = 0, sum_arc = 0;
  int n_arc = 0;
  for (const Vec3& x : points) {
    const double d = contour.distance(x);
    max_all = std::max(max_all, d), sum_all += d;
    double angle = std::atan2(x.y() - center.y(), x.x() - center.x());
    if (angle < -1e-9) angle += 2 * std::numbers::pi;
    if (angle >= arc_start_rad - 1e-9 && angle <= arc_end_rad)
      max_arc = std::max(max_arc, d), sum_arc += d, ++n_arc;
  }
  return {{"deviation_max_m", max_all},
          {"deviation_mean_m", points.empty() ? 0.0 : sum_all / double(points.size())},
          {"arc_deviation_max_m", max_arc},
          {"arc_deviation_mean_m", n_arc ? sum_arc / n_arc : 0.0},
          {"arc_start_deg", arc_start_rad / kDeg},
          {"arc_end_deg", arc_end_rad / kDeg}};
}

std::vector<Vec3> flange_points(const RolloutLog& log) {
  std::vector<Vec3> p;
  for (int r = 0; r < log.rows; ++r) p.push_back(log.point(r, LogColumn::Tool));
  return p;
}

}  // namespace

// the arc the APF-alone case plans over, about the obstacle's angle on the circle: from 90° before
// it to 45° past it (the paper's scene: the circle's start to 135°)
constexpr double kApfArcBefore = 90 * kDeg, kApfArcAfter = 45 * kDeg;

// the angle of a scenario's first obstacle about its circle's centre, in [0, 2 pi)
double obstacle_angle(const Scenario& s) {
  if (s.plan.obstacles.empty())
    throw Error(ErrorKind::Internal, "paper study: " + s.name + " has no obstacle");
  const Vec3 d = s.plan.obstacles.front().center_m - s.contour.center_m;
  double a = std::atan2(d.y(), d.x());
  return a < 0 ? a + 2 * std::numbers::pi : a;
}

json arc_deviation(const Scenario& o, const std::vector<Vec3>& points) {
  const double at = obstacle_angle(o);
  return deviation_from(o.contour.build(), o.contour.center_m, at - kApfArcBefore,
                        at + kApfArcAfter, points);
}

// a scenario named by the study: a built-in's name, or a file under the study's parts/
std::string scenario_source(const fs::path& root, const std::string& name) {
  return name.rfind("parts/", 0) == 0 ? (root / name).string() : name;
}

Vec3 circle_point(const Scenario& s, double angle) {
  return s.contour.center_m + s.contour.radius_m * Vec3(std::cos(angle), std::sin(angle), 0.0);
}

/// A track of a scenario (or of a file another part wrote) with optional gains from another
/// part's gains.toml; `obstacles_of` names a scenario whose obstacles and circle the run is
/// measured against (Figs. 14-15).
Part track_part(const std::string& name, const std::string& scenario, const std::string& file_of,
                const std::string& gains_of, ControllerKind controller,
                const std::string& obstacles_of, double rollout_steps) {
  Part p;
  p.name = name, p.kind = PartKind::Track;
  p.cost = rollout_steps;
  if (!file_of.empty()) p.deps.push_back(file_of);
  if (!gains_of.empty()) p.deps.push_back(gains_of);
  const std::string source = file_of.empty() ? scenario : "parts/" + file_of + "/contour.toml";
  p.command = "urtrace track " + source + " --controller " + to_string(controller) +
              (gains_of.empty() ? "" : " --gains parts/" + gains_of + "/gains.toml") +
              " --out parts/" + name;
  p.run = [=](const fs::path& dir, const fs::path& root, PartRun&) -> json {
    const Scenario s =
        load_scenario(file_of.empty() ? scenario_source(root, scenario) : (root / source).string());
    TrackRequest r;
    r.controller = controller;
    if (!gains_of.empty()) {
      r.gains = load_gains_file((root / "parts" / gains_of / "gains.toml").string());
      r.gains_source = "parts/" + gains_of + "/gains.toml";
    }
    const TrackResult out = track(s, r);
    write_track(dir, out);
    json extra = json::object();
    if (!obstacles_of.empty()) {
      const Scenario o = load_scenario(scenario_source(root, obstacles_of));
      extra["clearance"] = whole_arm_clearance(robot_model(o.robot), out.run.log, o.plan.obstacles);
      extra["deviation"] = arc_deviation(o, flange_points(out.run.log));
      extra["margin_m"] = o.plan.descent.margin_m;
    }
    return extra;
  };
  return p;
}

/// A plan, optionally tuned; `text` (if given) is written to the part's scenario.toml.
Part plan_part(const std::string& name, const std::string& scenario, const std::string& text,
               bool tune, const std::string& algorithm, int seed, const PaperBudget& b, double cost,
               const std::string& obstacles_of) {
  Part p;
  p.name = name, p.kind = PartKind::Plan;
  p.cost = cost;
  const std::string source = text.empty() ? scenario : "parts/" + name + "/scenario.toml";
  p.command = "urtrace plan " + source +
              (tune ? " --tune --algorithm " + algorithm + " --np " + std::to_string(b.apf_np) +
                          " --generations " + std::to_string(b.apf_generations) + " --seed " +
                          std::to_string(seed) + " --threads 1"
                    : std::string()) +
              " --out parts/" + name;
  p.run = [=](const fs::path& dir, const fs::path& root, PartRun& pr) -> json {
    const Scenario s = scenario_in(dir, scenario, text);
    PlanRequest r;
    r.tune = tune;
    tune::AlgorithmSettings a;
    a.algorithm = algorithm, a.np = b.apf_np, a.generations = b.apf_generations, a.seed = seed;
    r.tuning = part_tuning(a, dir, pr);
    if (!tune) r.tuning.checkpoint.clear(), r.tuning.resume = false;
    const PlanOutput out = plan(s, r);
    write_plan(dir, out);
    if (out.interrupted) {
      pr.interrupted = true;
      return json::object();
    }
    double kmax = 0;
    const double energy = bending_energy(out.result.points, &kmax);
    json extra = {{"bending_energy_rad2_per_m", energy},
                  {"turning_per_m_max", kmax},
                  {"reached", out.result.status == PlanStatus::Reached},
                  {"collision_free", out.result.min_clearance_m >= s.plan.descent.margin_m}};
    if (!obstacles_of.empty()) {
      const Scenario o = load_scenario(scenario_source(root, obstacles_of));
      extra["deviation"] = arc_deviation(o, out.result.points);
      extra["clearance"] = {{"min_clearance_m", out.result.min_clearance_m}};
      extra["margin_m"] = o.plan.descent.margin_m;
    }
    return extra;
  };
  return p;
}

/// Step responses towards `target_deg` (`target_flag` its CLI option: "--config 1" or "--target
/// a,b,...") of `shape`, with the scenario's gains under PDC and TDC, or with the PDC gains another
/// part tuned (`gains_of`, then PDC only).
Part step_part(const std::string& name, const std::string& scenario, const Joints& target_deg,
               const std::string& target_flag, const std::string& gains_of, const PaperBudget& b,
               StepShape shape = StepShape::Ramp) {
  Part p;
  p.name = name, p.kind = PartKind::Step;
  p.cost = b.step_duration_s * 1000 * (gains_of.empty() ? 2 : 1);
  if (!gains_of.empty()) p.deps.push_back(gains_of);
  const std::string source = gains_of.empty() ? scenario : "parts/" + name + "/scenario.toml";
  p.command = "urtrace step " + target_flag + " --scenario " + source + " --controller " +
              (gains_of.empty() ? "both" : "pdc") + " --shape " + to_string(shape) +
              " --duration-s " + format_number(b.step_duration_s) + " --out parts/" + name;
  p.run = [=](const fs::path& dir, const fs::path& root, PartRun&) -> json {
    std::string text;
    if (!gains_of.empty()) {
      const Gains g = load_gains_file((root / "parts" / gains_of / "gains.toml").string());
      text = with_gains(builtin_scenario_text(scenario), "pdc", g);
    }
    const Scenario s = scenario_in(dir, scenario, text);
    const Joints start = step_start_deg() * kDeg;
    std::vector<ControllerKind> kinds{ControllerKind::Pdc};
    if (gains_of.empty()) kinds.push_back(ControllerKind::Tdc);
    const auto runs =
        run_step_responses(s, start, target_deg * kDeg, shape, b.step_duration_s, kinds);
    write_step(dir, s, start, runs);
    return json::object();
  };
  return p;
}

/// The paper's configuration `config` (1 or 2) as a step part.
Part step_part(const std::string& name, const std::string& scenario, int config,
               const std::string& gains_of, const PaperBudget& b,
               StepShape shape = StepShape::Ramp) {
  return step_part(name, scenario, paper_step_target_deg(config),
                   "--config " + std::to_string(config), gains_of, b, shape);
}

/// Step targets beyond the paper's two, for the overshoot claim replicated over targets: every
/// joint uniform in a span of its limits (the shoulder above the base, the elbow short of
/// folding), portable draws, seed 2027 [deg].
std::vector<Joints> random_step_targets(int count) {
  tune::Engine engine(2027);
  const double lo[6] = {-170, -170, -150, -170, -170, -170}, hi[6] = {170, -10, 150, 170, 170, 170};
  std::vector<Joints> targets;
  for (int k = 0; k < count; ++k) {
    Joints t;
    for (int j = 0; j < 6; ++j)
      t[j] = std::round(lo[j] + (hi[j] - lo[j]) * tune::uniform01(engine));
    targets.push_back(t);
  }
  return targets;
}

std::string target_flag(const Joints& deg) {
  std::string s = "--target ";
  for (int j = 0; j < 6; ++j) s += (j ? "," : "") + format_number(deg[j]);
  return s;
}

namespace {

struct ZnJoint {
  double ku = NAN, tu = NAN;
  int trials = 0;
  std::string detail;
};

// closed-loop Ziegler-Nichols for joint j: P only on j (the others keep the hand PID), a
// 0.01 rad step from `start`, kp raised by 1.5x from 10 until the joint oscillates without
// decaying (amplitude over the last third of 1 s at least 0.9 of the first third's, and at least
// four crossings of the target); Tu from the crossings
ZnJoint ultimate_gain(const Scenario& s, const RobotModel& robot, const mjModel& model,
                      const Joints& start, int j, const Gains& hand) {
  ZnJoint z;
  Joints target = start;
  target[j] += 0.01;
  const double duration = 1.0;
  const Reference ref = make_step_reference(robot, model, start, target, j, StepShape::Step,
                                            duration, model.opt.timestep);
  RolloutSettings settings = s.rollout;
  settings.settle_s = 0;
  settings.divergence_error_rad = 4 * std::numbers::pi;
  settings.divergence_speed_factor = 100;
  const MjDataPtr data = make_data(model);
  RolloutLog log;
  log.reserve(rollout_steps(ref, settings));
  for (double kp = 10; kp <= 1e6; kp *= 1.5) {
    ++z.trials;
    Gains g = hand;
    g.kp[j] = kp, g.kd[j] = 0, g.ki[j] = 0;
    auto controller = make_controller(ControllerKind::Tdc, robot, ref, g, s.controller_options);
    const RolloutResult r = rollout(model, *data, robot, ref, nullptr, *controller, settings, &log);
    if (r.status != RolloutStatus::Completed) continue;
    const int n = log.rows, skip = n / 10;
    const int third = (n - skip) / 3;
    double a1 = 0, a3 = 0;
    std::vector<double> crossings;
    double prev = log.at(skip, LogColumn::Q, j) - target[j];
    for (int i = skip; i < n; ++i) {
      const double e = log.at(i, LogColumn::Q, j) - target[j];
      if (i < skip + third) a1 = std::max(a1, std::abs(e));
      if (i >= n - third) a3 = std::max(a3, std::abs(e));
      if ((e > 0) != (prev > 0)) crossings.push_back(log.at(i, LogColumn::Time));
      prev = e;
    }
    if (crossings.size() >= 4 && a1 > 0 && a3 >= 0.9 * a1) {
      z.ku = kp;
      z.tu = 2 * (crossings.back() - crossings.front()) / double(crossings.size() - 1);
      return z;
    }
  }
  z.detail = "no sustained oscillation for kp up to 1e6";
  return z;
}

}  // namespace

/// Closed-loop Ziegler-Nichols per joint in simulation, at the start of `scenario`'s contour; the
/// classic PID rules kp = 0.6 Ku, ki = 1.2 Ku/Tu, kd = 0.075 Ku·Tu, clipped to the scenario's PDC
/// tuning box (the box DE searches). Writes gains.toml and summary.json.
Part zn_part(const std::string& name, const std::string& scenario) {
  Part p;
  p.name = name, p.kind = PartKind::Zn;
  p.cost = 6 * 25 * 1000;
  p.command =
      "(no single command: the study's closed-loop Ziegler-Nichols search, "
      "src/paper/parts.cpp ultimate_gain)";
  p.run = [=](const fs::path& dir, const fs::path&, PartRun&) -> json {
    const Scenario s = load_scenario(scenario);
    const TrackingModel prepared = prepare_track(s, ControllerKind::Pdc);
    const RobotModel& robot = robot_model(s.robot);
    const Gains hand = scenario_gains(s, ControllerKind::Tdc);
    const Joints start = prepared.reference.q.front();
    const GainBounds& box = s.tune.bounds_for(ControllerKind::Pdc);
    Gains zn = scenario_gains(s, ControllerKind::Pdc), raw = zn;
    json joints = json::array();
    for (int j = 0; j < 6; ++j) {
      const ZnJoint z = ultimate_gain(s, robot, *prepared.model, start, j, hand);
      json e = {{"joint", j + 1}, {"trials", z.trials}};
      if (std::isfinite(z.ku)) {
        raw.kp[j] = 0.6 * z.ku, raw.ki[j] = 1.2 * z.ku / z.tu, raw.kd[j] = 0.075 * z.ku * z.tu;
        e["ku"] = z.ku, e["tu_s"] = z.tu;
      } else {
        e["ku"] = nullptr, e["detail"] = z.detail + "; the hand gains kept";
      }
      zn.kp[j] = std::clamp(raw.kp[j], box.lower.kp[j], box.upper.kp[j]);
      zn.kd[j] = std::clamp(raw.kd[j], box.lower.kd[j], box.upper.kd[j]);
      zn.ki[j] = std::clamp(raw.ki[j], box.lower.ki[j], box.upper.ki[j]);
      joints.push_back(e);
    }
    ensure_directory(dir);
    write_file_atomic(dir / "gains.toml", gains_to_toml(zn, ControllerKind::Pdc));
    const json summary = {
        {"method",
         "closed-loop Ziegler-Nichols per joint in simulation: P only on the joint (the others "
         "under the hand TDC gains), a 0.01 rad step from the contour's start, kp raised by 1.5x "
         "from 10 until the oscillation no longer decays (last third of 1 s >= 0.9 x the first), "
         "Tu from the target crossings; kp = 0.6 Ku, ki = 1.2 Ku/Tu, kd = 0.075 Ku Tu, clipped "
         "to the scenario's PDC tuning box"},
        {"scenario", s.name},
        {"joints", joints},
        {"gains_unclipped", raw},
        {"gains", zn},
        {"gains_paper_layout",
         {{"kp", paper_layout(zn.kp)}, {"kd", paper_layout(zn.kd)}, {"ki", paper_layout(zn.ki)}}}};
    write_file_atomic(dir / "summary.json", summary.dump(2) + "\n");
    return json::object();
  };
  return p;
}

/// Random planar scenes for the smoothness claim: paper-apf's start and goal with one circular
/// obstacle of radius 30-70 mm placed within 40 mm of the straight line's middle 60 %
/// (portable draws, seed 2026); each scene's TOML.
std::vector<std::string> random_apf_scenes(int count) {
  const std::string base = builtin_scenario_text("paper-apf");
  const std::size_t at = base.find("[[obstacles]]");
  tune::Engine engine(2026);
  std::vector<std::string> scenes;
  for (int k = 0; k < count; ++k) {
    const double along = 0.2 + 0.6 * tune::uniform01(engine);
    const double off = -0.04 + 0.08 * tune::uniform01(engine);
    const double radius = 0.03 + 0.04 * tune::uniform01(engine);
    const double y = -0.25 + 0.5 * along;
    char obstacle[256];
    std::snprintf(obstacle, sizeof obstacle,
                  "[[obstacles]]\nname = \"circle\"\ntype = \"sphere\"\ncenter_m = [%s, %s, "
                  "0.3]\nradius_m = %s\n",
                  format_double(0.45 + off).c_str(), format_double(y).c_str(),
                  format_double(radius).c_str());
    scenes.push_back(base.substr(0, at) + obstacle);
  }
  return scenes;
}

/// The sphere's angles on the circle of the obstacle claims' placements [deg]: the paper's
/// scene's first, then every 30 deg while the APF's arc (90 deg before it to 45 deg past it)
/// stays within the tracked turn.
const std::vector<int> kPlacementsDeg{90, 120, 150, 180, 210, 240, 270, 300};

std::string placement_suffix(int deg) {
  return deg == 90 ? "" : "-at" + std::to_string(deg);
}

/// Figs. 14-15's three cases with the sphere at `deg` on the circle: the contour-following field
/// tuned by DE (seed `seed`) then tracked under PDC (pdc-apf-plan, pdc-apf), PDC on the circle
/// ignoring the sphere (pdc-ignore) and the whole-arm APF alone over the arc (apf). The paper's
/// scene (90 deg) keeps the names Figs. 14-15 use.
void placement_parts(std::vector<Part>& parts, int deg, int seed, const PaperBudget& b) {
  const std::string x = placement_suffix(deg);
  const bool paper = deg == 90;
  std::string text = builtin_scenario_text("paper-pdc-apf");
  const Scenario base = load_scenario("paper-pdc-apf");
  const Vec3 c = circle_point(base, deg * kDeg);
  if (!paper)
    text = replace_once(
        text, "center_m = [0.1, 0.4, 0.27]",
        "center_m = [" + format_double(c.x()) + ", " + format_double(c.y()) + ", 0.27]");
  const std::string plan = paper ? "pdc-apf-plan-s1" : "pdc-apf-plan" + x;
  const std::string scene = paper ? "paper-pdc-apf" : "parts/" + plan + "/scenario.toml";
  parts.push_back(plan_part(plan, "paper-pdc-apf", paper ? "" : text, true, "de", seed, b,
                            double(b.apf_np) * (b.apf_generations + 1) * 150, ""));
  parts.push_back(track_part(paper ? "pdc-apf-s1" : "pdc-apf" + x, "", plan, "",
                             ControllerKind::Pdc, scene, kCircularSteps * 1.04));
  parts.push_back(
      track_part("pdc-ignore" + x, scene, "", "", ControllerKind::Pdc, scene, kCircularSteps));
  if (!paper) parts.back().deps.push_back(plan);
  const Vec3 a = circle_point(base, deg * kDeg - kApfArcBefore),
             g = circle_point(base, deg * kDeg + kApfArcAfter);
  const std::string apf = "apf" + x;
  const std::string apf_text = replace_once(
      text, "mode = \"contour\"",
      "mode = \"whole-arm\"\nstart_m = [" + format_double(a.x()) + ", " + format_double(a.y()) +
          ", " + format_double(a.z()) + "]\ngoal_m = [" + format_double(g.x()) + ", " +
          format_double(g.y()) + ", " + format_double(g.z()) + "]");
  parts.push_back(plan_part(apf, "paper-pdc-apf", apf_text, false, "de", 1, b, 2000,
                            "parts/" + apf + "/scenario.toml"));
}

std::vector<Part> study_parts(int seeds, const PaperBudget& b) {
  std::vector<Part> parts;
  const std::vector<std::pair<std::string, double>> contours{{"linear", kLinearSteps},
                                                             {"circular", kCircularSteps}};
  const auto sname = [](const std::string& contour) { return "paper-" + contour; };
  for (int seed = 1; seed <= seeds; ++seed) {
    const std::string sx = "-s" + std::to_string(seed);
    // Tables 4-6, Figs. 3-8: DE-tuned PDC-PID under each fitness on both contours
    for (const auto& [contour, steps] : contours)
      for (Fitness f : {Fitness::Ise, Fitness::Iae, Fitness::Msdae})
        parts.push_back(tune_part("tune-" + contour + "-" + to_string(f) + "-de-pdc" + sx,
                                  sname(contour), "", f, "de", ControllerKind::Pdc, seed, b,
                                  steps));
    // PDC against TDC at the same budget
    for (const auto& [contour, steps] : contours)
      parts.push_back(tune_part("tune-" + contour + "-iae-de-tdc" + sx, sname(contour), "",
                                Fitness::Iae, "de", ControllerKind::Tdc, seed, b, steps));
    // DE against PSO, GA and urtrace's stronger tuners at equal budget
    for (const std::string& a : paper_compared_tuners())
      if (a != "de")
        parts.push_back(tune_part("tune-linear-iae-" + a + "-pdc" + sx, "paper-linear", "",
                                  Fitness::Iae, a, ControllerKind::Pdc, seed, b, kLinearSteps));
    // PDC's master-speed floor at 0.5 rad/s against the scenarios' 0.2, both contours
    for (const auto& [contour, steps] : contours)
      parts.push_back(tune_part(
          "tune-" + contour + "-iae-de-pdc-floor05" + sx, sname(contour),
          replace_once(builtin_scenario_text(sname(contour)), "master_speed_floor_rad_s = 0.2",
                       "master_speed_floor_rad_s = 0.5"),
          Fitness::Iae, "de", ControllerKind::Pdc, seed, b, steps));
    // the paper's law without gravity feed-forward
    parts.push_back(
        tune_part("tune-linear-iae-de-pdc-nogff" + sx, "paper-linear",
                  replace_once(builtin_scenario_text("paper-linear"), "gravity_feedforward = true",
                               "gravity_feedforward = false"),
                  Fitness::Iae, "de", ControllerKind::Pdc, seed, b, kLinearSteps));
    // step responses once DE-tuned (the claim of no overshoot)
    for (const auto& [contour, steps] : contours)
      for (int config : {1, 2})
        parts.push_back(step_part("step-c" + std::to_string(config) + "-" + contour + "-tuned" + sx,
                                  "paper-linear", config, "tune-" + contour + "-iae-de-pdc" + sx,
                                  b));
    // Table 7, Figs. 11-13: the APF tuned by DE
    parts.push_back(plan_part("apf-tune" + sx, "paper-apf", "", true, "de", seed, b,
                              double(b.apf_np) * (b.apf_generations + 1) * 40, ""));
  }
  // hand-gain step responses (Figs. 9-10): ramps and true steps
  for (int config : {1, 2}) {
    parts.push_back(step_part("step-c" + std::to_string(config), "paper-linear", config, "", b));
    parts.push_back(step_part("step-c" + std::to_string(config) + "-true", "paper-linear", config,
                              "", b, StepShape::Step));
  }
  // the overshoot claim over more targets than the paper's two (a step response depends on its
  // target, not on a seed)
  const std::vector<Joints> targets = random_step_targets(b.step_targets);
  for (std::size_t k = 0; k < targets.size(); ++k)
    parts.push_back(step_part("step-target" + std::to_string(k + 1), "paper-linear", targets[k],
                              target_flag(targets[k]), "", b));
  // Table 7's intensities as printed (Fig. 12's comparison)
  parts.push_back(plan_part("apf-table7", "paper-apf", "", false, "de", 1, b, 100, ""));
  // a traditional tuning: closed-loop Ziegler-Nichols per joint, then both contours
  parts.push_back(zn_part("zn", "paper-linear"));
  for (const auto& [contour, steps] : contours) {
    parts.push_back(track_part("track-" + contour + "-zn", sname(contour), "", "zn",
                               ControllerKind::Pdc, "", steps));
    parts.push_back(track_part("track-" + contour + "-hand", sname(contour), "", "",
                               ControllerKind::Pdc, "", steps));
  }
  // Figs. 14-15's three cases, in the paper's scene and with the sphere elsewhere on the circle
  // (the claims c9 and c10 replicate over placements: the field's tuning gives one path whatever
  // the seed)
  for (int k = 0; k < std::min(b.obstacle_placements, int(kPlacementsDeg.size())); ++k)
    placement_parts(parts, kPlacementsDeg[std::size_t(k)], k + 1, b);
  // the smoothness claim over random planar scenes: Table 7's intensities against DE-tuned ones
  const std::vector<std::string> scenes = random_apf_scenes(b.random_scenes);
  for (std::size_t k = 0; k < scenes.size(); ++k) {
    const std::string kx = "apf-scene" + std::to_string(k + 1);
    parts.push_back(plan_part(kx + "-table7", "paper-apf", scenes[k], false, "de", 1, b, 100, ""));
    parts.push_back(plan_part(kx + "-de", "paper-apf", scenes[k], true, "de", 1, b,
                              double(b.apf_np) * (b.apf_generations + 1) * 40, ""));
  }
  return parts;
}

}  // namespace paper

}  // namespace urtrace
