#include "urtrace/study/plan.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>
#include <thread>

#include <Eigen/Geometry>

#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/io/json.hpp"
#include "urtrace/sim/reference.hpp"
#include "urtrace/tune/run.hpp"

namespace urtrace {
namespace {

void refuse_inside(const std::vector<Obstacle>& obstacles, const Vec3& p, const char* what) {
  for (const Obstacle& o : obstacles)
    if (distance_to(o, p).d <= 0)
      throw_infeasible(std::string(what) + " " + format_point(p) + " lies inside obstacle '" +
                       o.name + "'");
}

void refuse_arm_inside(const RobotModel& robot, const std::vector<Obstacle>& obstacles,
                       const Joints& q, const char* what) {
  for (const Obstacle& o : obstacles)
    if (arm_clearance(robot, q, {o}) <= 0)
      throw_infeasible(std::string("at the ") + what + " configuration the arm touches obstacle '" +
                       o.name + "'");
}

// a scene's fixed parts, shared by every planning call of a tuning run
struct Scene {
  const Scenario* scenario = nullptr;
  std::string mode;
  Vec3 start = Vec3::Zero(), goal = Vec3::Zero();
  Joints q_start = Joints::Zero(), q_goal = Joints::Zero();
  std::optional<Contour> contour;
  const RobotModel* robot = nullptr;
};

Scene make_scene(const Scenario& s, const std::string& mode) {
  Scene sc;
  sc.scenario = &s;
  sc.mode = mode;
  const PlanSpec& p = s.plan;
  for (const Obstacle& o : p.obstacles) o.validate();
  if (mode == "contour") {
    if (!s.has_contour)
      throw_bad_input("plan --mode contour: scenario '" + s.name + "' has no [contour]");
    sc.contour = s.contour.build();
    refuse_inside(p.obstacles, sc.contour->point_at(0), "the contour's start");
    refuse_inside(p.obstacles, sc.contour->point_at(sc.contour->length_m()), "the contour's end");
    return sc;
  }
  if (!p.goal_m) throw_bad_input("[plan] needs goal_m");
  sc.goal = *p.goal_m;
  if (mode == "point") {
    if (!p.start_m) throw_bad_input("[plan] needs start_m");
    sc.start = *p.start_m;
    refuse_inside(p.obstacles, sc.start, "the start");
    refuse_inside(p.obstacles, sc.goal, "the goal");
    return sc;
  }
  // whole arm: start from [start] q_rad or from start_m through IK; the goal pose through IK
  sc.robot = &robot_model(s.robot);
  const RobotModel& robot = *sc.robot;
  if (s.start_q) {
    sc.q_start = *s.start_q;
  } else {
    if (!p.start_m) throw_bad_input("[plan] whole-arm needs [start] q_rad or start_m");
    IkOptions o;
    o.seed = default_seed(*p.start_m);
    const IkResult ik = inverse_kinematics(robot, {*p.start_m, s.tool_rotation}, o);
    if (ik.status == IkStatus::Unreachable)
      throw_infeasible("the start " + format_point(*p.start_m) +
                       " is out of the arm's reach: " + ik.reason);
    sc.q_start = ik.solutions[0].q;
  }
  sc.start = forward_kinematics(robot, sc.q_start).p;
  IkOptions o;
  o.seed = sc.q_start;
  const IkResult ik = inverse_kinematics(robot, {sc.goal, s.tool_rotation}, o);
  if (ik.status == IkStatus::Unreachable)
    throw_infeasible("the goal " + format_point(sc.goal) +
                     " is out of the arm's reach: " + ik.reason);
  sc.q_goal = ik.solutions[0].q;
  refuse_arm_inside(robot, p.obstacles, sc.q_start, "start");
  refuse_arm_inside(robot, p.obstacles, sc.q_goal, "goal");
  return sc;
}

struct Planned {
  PlanResult plan;
  ContourFollowResult contour;
  double fitness = 0;
};

Planned plan_scene(const Scene& sc, const FieldParameters& field) {
  const PlanSpec& p = sc.scenario->plan;
  Planned out;
  if (sc.mode == "contour") {
    out.contour = follow_contour(field, p.descent, *sc.contour, p.obstacles, p.contour_samples);
    out.plan = out.contour.plan;
    out.fitness = contour_fitness(out.contour, p.descent.margin_m);
    return out;
  }
  if (sc.mode == "point") {
    out.plan = plan_point(field, p.descent, sc.start, sc.goal, p.obstacles);
  } else {
    PlanSpec spec = p;
    spec.field = field;
    const ArmPlanSettings arm = whole_arm_settings(spec);
    out.plan =
        plan_whole_arm(*sc.robot, arm.field, arm.descent, sc.q_start, sc.q_goal, p.obstacles);
  }
  out.fitness = apf_fitness(out.plan, (sc.goal - sc.start).norm(), p.descent.margin_m);
  return out;
}

// the intensities tuned: (k_r, k_a, k_o), or (k_a, k_o) for the contour field
class ApfProblem final : public tune::Problem {
 public:
  explicit ApfProblem(const Scene& scene) : scene_(scene) {}
  std::size_t dimension() const override { return scene_.mode == "contour" ? 2 : 3; }
  tune::Bounds bounds() const override {
    return {tune::Vector(dimension(), 0.0), tune::Vector(dimension(), 10000.0)};
  }
  double fitness(const double* x, int) const override {
    return plan_scene(scene_, field_from(x)).fitness;
  }
  FieldParameters field_from(const double* x) const {
    FieldParameters f = scene_.scenario->plan.field;
    if (dimension() == 2) {
      f.k_a = x[0], f.k_o = x[1];
    } else {
      f.k_r = x[0], f.k_a = x[1], f.k_o = x[2];
    }
    return f;
  }

 private:
  const Scene& scene_;
};

std::string path_csv(const PlanResult& r, bool joints) {
  std::string out = "s,x_m,y_m,z_m,clearance_m";
  if (joints)
    for (int j = 1; j <= 6; ++j) out += ",q" + std::to_string(j) + "_rad";
  out += "\n";
  double s = 0;
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    if (i) s += (r.points[i] - r.points[i - 1]).norm();
    const Vec3& p = r.points[i];
    out += format_double(s) + "," + format_double(p.x()) + "," + format_double(p.y()) + "," +
           format_double(p.z()) + "," + format_double(r.clearance_m[i]);
    if (joints)
      for (int j = 0; j < 6; ++j) out += "," + format_double(r.q[i][j]);
    out += "\n";
  }
  return out;
}

// the potential on a grid in the start's horizontal plane around the whole scene (paper Fig. 13)
std::string potential_csv(const Scene& sc, const FieldParameters& field, int n) {
  const PlanSpec& p = sc.scenario->plan;
  Eigen::AlignedBox3d box(sc.start);
  box.extend(sc.goal);
  for (const Obstacle& o : p.obstacles) {
    const Vec3 r =
        Vec3::Constant(o.type == ObstacleType::Box ? o.half_extents_m.norm() : o.radius_m);
    const Vec3 c = o.type == ObstacleType::Capsule ? Vec3((o.from_m + o.to_m) / 2) : o.center_m;
    box.extend(c - r);
    box.extend(c + r);
  }
  const double pad = 0.25 * std::max(box.sizes().x(), box.sizes().y()) + 0.02;
  std::string out = "x_m,y_m,potential\n";
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = box.min().x() - pad + (box.sizes().x() + 2 * pad) * i / (n - 1);
      const double y = box.min().y() - pad + (box.sizes().y() + 2 * pad) * j / (n - 1);
      const Vec3 q(x, y, sc.start.z());
      const double u = point_clearance(p.obstacles, q) <= 0
                           ? NAN
                           : point_potential(field, sc.start, sc.goal, p.obstacles, q);
      out += format_double(x) + "," + format_double(y) + "," +
             (std::isfinite(u) ? format_double(u) : std::string("")) + "\n";
    }
  return out;
}

nlohmann::json obstacles_json(const std::vector<Obstacle>& obstacles) {
  nlohmann::json a = nlohmann::json::array();
  for (const Obstacle& o : obstacles) {
    nlohmann::json j = {{"name", o.name}, {"type", to_string(o.type)}};
    if (o.type == ObstacleType::Capsule) {
      j["from_m"] = json_array(o.from_m), j["to_m"] = json_array(o.to_m),
      j["radius_m"] = o.radius_m;
    } else if (o.type == ObstacleType::Box) {
      j["center_m"] = json_array(o.center_m), j["half_extents_m"] = json_array(o.half_extents_m);
    } else {
      j["center_m"] = json_array(o.center_m), j["radius_m"] = o.radius_m;
    }
    a.push_back(j);
  }
  return a;
}

}  // namespace

ArmPlanSettings whole_arm_settings(const PlanSpec& plan) {
  ArmPlanSettings a{plan.field, plan.descent};
  a.field.kind = FieldKind::Khatib;
  a.descent.step_m = std::min(plan.descent.step_m * 5, 0.02);  // joint-space steps [rad]
  a.descent.tolerance_m = 1e-3;
  return a;
}

double apf_fitness(const PlanResult& r, double straight_m, double margin_m) {
  const double l0 = std::max(straight_m, 1e-9);
  double f = r.length_m / l0 + 0.1 * r.turning_rad / std::numbers::pi;
  if (margin_m > 0) f += 100 * std::max(0.0, margin_m - r.min_clearance_m) / margin_m;
  if (r.status != PlanStatus::Reached) f += 10 + 10 * r.final_error_m / l0;
  return f;
}

double contour_fitness(const ContourFollowResult& r, double margin_m) {
  const double m = std::max(margin_m, 1e-9);
  return r.deviation_mean_m / m + 100 * std::max(0.0, margin_m - r.plan.min_clearance_m) / m;
}

PlanOutcome run_plan(const Scenario& s, const PlanRequest& req, const std::atomic<bool>* stop) {
  if (!s.has_plan) throw_bad_input("scenario '" + s.name + "' has no [plan] table");
  const std::string mode = req.mode.empty() ? s.plan.mode : req.mode;
  if (mode != "point" && mode != "whole-arm" && mode != "contour")
    throw_bad_input("--mode must be point, whole-arm or contour, got '" + mode + "'");
  if (req.tune && mode == "whole-arm")
    throw_bad_input(
        "--tune: tuning the whole-arm field is not offered; tune point or contour mode");
  if (req.tune) req.settings.validate();
  const Scene scene = make_scene(s, mode);
  ensure_directory(req.out);

  PlanOutcome out;
  FieldParameters field = s.plan.field;
  if (mode == "contour") field.kind = FieldKind::Khatib;
  nlohmann::json tuning = nullptr;
  if (req.tune) {
    ApfProblem problem(scene);
    const int threads =
        req.threads > 0 ? req.threads : std::max(1, int(std::thread::hardware_concurrency()));
    tune::ThreadPoolEvaluator evaluator(threads);
    auto algorithm = tune::make_algorithm(req.settings);
    tune::RunOptions o;
    o.checkpoint = req.out / "checkpoint.json";
    o.resume = req.resume;
    o.stop = stop;
    o.fingerprint = {{"scenario", s.name}, {"mode", mode}};
    if (!req.quiet)
      o.on_generation = [](const tune::GenerationRecord& r) {
        std::fprintf(stderr, "plan --tune: generation %d  evaluations %ld  best %.6g  mean %.6g\n",
                     r.generation, r.evaluations, r.best, r.mean);
      };
    const auto run = tune::run_optimisation(problem, *algorithm, evaluator, req.settings, o);
    write_file_atomic(req.out / "history.csv", tune::history_csv(run.history));
    if (run.interrupted) {
      out.interrupted = true;
      return out;
    }
    const FieldParameters defaults = field;
    field = problem.field_from(run.best_x.data());
    tuning = {{"algorithm", algorithm->describe()},
              {"seed", req.settings.seed},
              {"threads", threads},
              {"evaluations", run.evaluations},
              {"elapsed_s", run.elapsed_s},
              {"best_fitness", run.best_f},
              {"default_fitness", plan_scene(scene, defaults).fitness},
              {"bounds", {0.0, 10000.0}}};
  }

  const Planned planned = plan_scene(scene, field);
  out.result = planned.plan;
  const PlanResult& r = out.result;
  nlohmann::json j;
  j["status"] = to_string(r.status);
  if (!r.detail.empty()) j["detail"] = r.detail;
  j["mode"] = mode;
  j["scenario"] = {{"name", s.name}, {"source", s.source}, {"description", s.description}};
  j["field"] = {{"kind", to_string(mode == "whole-arm" ? FieldKind::Khatib : field.kind)},
                {"k_r", field.k_r},
                {"k_a", field.k_a},
                {"k_o", field.k_o},
                {"influence_m", field.influence_m},
                {"gnron_n", field.gnron_n}};
  j["path_length_m"] = r.length_m;
  j["min_clearance_m"] = r.min_clearance_m;
  j["margin_m"] = s.plan.descent.margin_m;
  j["clearance_ok"] = r.min_clearance_m >= s.plan.descent.margin_m;
  j["final_error_m"] = r.final_error_m;
  j["turning_rad"] = r.turning_rad;
  j["iterations"] = r.iterations;
  j["escapes_used"] = r.escapes_used;
  j["planning_s"] = r.planning_s;
  j["fitness"] = planned.fitness;
  j["fitness_definition"] =
      mode == "contour" ? "deviation_mean/margin + 100*max(0, margin - min_clearance)/margin"
                        : "L/L0 + 0.1*turning/pi + 100*max(0, margin - min_clearance)/margin "
                          "+ (not reached: 10 + 10*final_error/L0)";
  j["obstacles"] = obstacles_json(s.plan.obstacles);
  j["start_m"] = json_array(mode == "contour" ? scene.contour->point_at(0) : scene.start);
  if (mode != "contour") j["goal_m"] = json_array(scene.goal);
  if (mode == "contour") {
    j["deviation_max_m"] = planned.contour.deviation_max_m;
    j["deviation_mean_m"] = planned.contour.deviation_mean_m;
    j["equilibrium_residual_max_m"] = planned.contour.equilibrium_residual_max_m;
    j["equilibrium_tolerance_m"] = planned.contour.equilibrium_tolerance_m;
    j["equilibrium_iterations_max"] = planned.contour.equilibrium_iterations_max;
    j["equilibrium_solver"] =
        s.plan.descent.lift_only
            ? "per station: |k_a (x - c) + e_z dU/dz| / k_a <= tolerance, x - c along z; "
              "bracketed Newton/bisection, central-difference derivative"
            : "per station: |k_a (x - c) + P grad U| / k_a <= tolerance, x - c normal to the "
              "tangent; damped Newton, central-difference Jacobian, backtracking on |F|";
    j["stations"] = int(r.points.size());
  }
  if (mode == "whole-arm")
    j["clearance_check"] = "arm capsules against the obstacles at every sample and midway between";
  if (!tuning.is_null()) j["tuning"] = tuning;
  out.summary = j;

  write_file_atomic(req.out / "path.csv", path_csv(r, mode == "whole-arm"));
  if (mode == "point")
    write_file_atomic(req.out / "potential.csv", potential_csv(scene, field, s.plan.grid_points));
  if (mode == "contour") {
    std::vector<Vec3> pts;
    for (const Vec3& p : r.points)
      if (pts.empty() || (p - pts.back()).norm() > 1e-6) pts.push_back(p);
    const double duration =
        s.contour.duration_s * r.length_m / std::max(scene.contour->length_m(), 1e-9);
    write_file_atomic(req.out / "contour.toml", scenario_with_polyline(s, pts, duration));
  }
  write_file_atomic(req.out / "summary.json", j.dump(2) + "\n");
  return out;
}

}  // namespace urtrace
