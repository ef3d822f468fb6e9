#include "urtrace/plan/scene.hpp"

#include <cmath>
#include <iterator>
#include <numbers>

#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/io/json.hpp"
#include "urtrace/robot/kinematics.hpp"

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

}  // namespace

const char* to_string(PlanMode mode) {
  switch (mode) {
    case PlanMode::Point:
      return "point";
    case PlanMode::WholeArm:
      return "whole-arm";
    case PlanMode::Contour:
      return "contour";
  }
  return "unknown";
}

PlanMode parse_plan_mode(const std::string& name) {
  std::string known;
  const std::size_t n = std::size(kPlanModes);
  for (std::size_t i = 0; i < n; ++i) {
    if (name == to_string(kPlanModes[i])) return kPlanModes[i];
    known += std::string(i == 0 ? "" : i + 1 == n ? " or " : ", ") + to_string(kPlanModes[i]);
  }
  throw_bad_setting("mode", "mode must be " + known + ", got '" + name + "'");
}

namespace {

// contour mode: the contour, and the arm that will track it bent, seeded as its reference is
PlanScene contour_scene(PlanScene sc, const PlanSpec& p, const SceneInputs& in) {
  if (!in.contour) throw_bad_input("plan --mode contour: the scenario has no [contour]");
  sc.contour = in.contour;
  refuse_inside(p.obstacles, sc.contour->point_at(0), "the contour's start");
  refuse_inside(p.obstacles, sc.contour->point_at(sc.contour->length_m()), "the contour's end");
  sc.robot = &robot_model(in.robot);
  sc.tool_rotation = in.tool_rotation;
  sc.contour_seed = in.start_q.value_or(default_seed(sc.contour->point_at(0)));
  return sc;
}

Vec3 goal_of(const PlanSpec& p, PlanMode mode) {
  if (!p.goal_m)
    throw_bad_setting("goal_m", std::string("goal_m: ") + to_string(mode) + " mode needs a goal");
  return *p.goal_m;
}

PlanScene point_scene(PlanScene sc, const PlanSpec& p) {
  sc.goal = goal_of(p, PlanMode::Point);
  if (!p.start_m) throw_bad_setting("start_m", "start_m: point mode needs a start");
  sc.start = *p.start_m;
  refuse_inside(p.obstacles, sc.start, "the start");
  refuse_inside(p.obstacles, sc.goal, "the goal");
  return sc;
}

// whole arm: start from [start] q_rad or from start_m through IK; the goal pose through IK
PlanScene whole_arm_scene(PlanScene sc, const PlanSpec& p, const SceneInputs& in) {
  sc.goal = goal_of(p, PlanMode::WholeArm);
  sc.robot = &robot_model(in.robot);
  const RobotModel& robot = *sc.robot;
  if (in.start_q) {
    sc.q_start = *in.start_q;
  } else {
    if (!p.start_m)
      throw_bad_setting("start_m", "start_m: whole-arm mode needs start_m or [start] q_rad");
    IkOptions o;
    o.seed = default_seed(*p.start_m);
    const IkResult ik = inverse_kinematics(robot, {*p.start_m, in.tool_rotation}, o);
    if (ik.status == IkStatus::Unreachable)
      throw_infeasible("the start " + format_point(*p.start_m) +
                       " is out of the arm's reach: " + ik.reason);
    sc.q_start = ik.solutions[0].q;
  }
  sc.start = forward_kinematics(robot, sc.q_start).p;
  IkOptions o;
  o.seed = sc.q_start;
  const IkResult ik = inverse_kinematics(robot, {sc.goal, in.tool_rotation}, o);
  if (ik.status == IkStatus::Unreachable)
    throw_infeasible("the goal " + format_point(sc.goal) +
                     " is out of the arm's reach: " + ik.reason);
  sc.q_goal = ik.solutions[0].q;
  refuse_arm_inside(robot, p.obstacles, sc.q_start, "start");
  refuse_arm_inside(robot, p.obstacles, sc.q_goal, "goal");
  return sc;
}

}  // namespace

PlanScene make_scene(const PlanSpec& p, PlanMode mode, const SceneInputs& in) {
  PlanScene sc;
  sc.spec = &p;
  sc.mode = mode;
  for (const Obstacle& o : p.obstacles) o.validate();
  // no obstacle, no clearance to report (and nothing for a potential field to do)
  if (p.obstacles.empty())
    throw_bad_setting("obstacles", "obstacles: a plan needs at least one obstacle");
  switch (mode) {  // no default: -Wswitch names a mode without its scene here
    case PlanMode::Contour:
      return contour_scene(sc, p, in);
    case PlanMode::Point:
      return point_scene(sc, p);
    case PlanMode::WholeArm:
      return whole_arm_scene(sc, p, in);
  }
  throw Error(ErrorKind::Internal, "make_scene: no scene for this plan mode");
}

ScenePlan plan_scene(const PlanScene& sc, const FieldParameters& field) {
  const PlanSpec& p = *sc.spec;
  ScenePlan out;
  switch (sc.mode) {  // no default: -Wswitch names a mode without its planner here
    case PlanMode::Contour:
      out.contour = follow_contour(field, p.descent, *sc.contour, p.obstacles, p.contour_samples);
      if (sc.robot)
        out.contour.arm = tool_path_arm_clearance(
            *sc.robot, sc.tool_rotation, out.contour.plan.points, sc.contour_seed, p.obstacles);
      out.plan = out.contour.plan;
      out.fitness = contour_fitness(out.contour, p.descent.margin_m);
      return out;
    case PlanMode::Point:
      out.plan = plan_point(field, p.descent, sc.start, sc.goal, p.obstacles);
      break;
    case PlanMode::WholeArm: {
      PlanSpec spec = p;
      spec.field = field;
      const ArmPlanSettings arm = whole_arm_settings(spec);
      out.plan =
          plan_whole_arm(*sc.robot, arm.field, arm.descent, sc.q_start, sc.q_goal, p.obstacles);
      break;
    }
  }
  out.fitness = apf_fitness(out.plan, (sc.goal - sc.start).norm(), p.descent.margin_m);
  return out;
}

ArmPlanSettings whole_arm_settings(const PlanSpec& plan) {
  ArmPlanSettings a;
  a.field = plan.field;
  a.field.kind = FieldKind::Khatib;
  const DescentSettings& d = plan.descent;
  a.descent.step_rad = std::min(d.step_m * 5, 0.02);
  a.descent.tolerance_rad = 1e-3;
  a.descent.max_iterations = d.max_iterations;
  a.descent.margin_m = d.margin_m;
  a.descent.stall_window = d.stall_window;
  a.descent.escapes = d.escapes;
  a.descent.escape_steps = d.escape_steps;
  a.descent.seed = d.seed;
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
  // the tool's clearance and, where the scene has an arm, the whole arm's along the bent contour
  double c = r.plan.min_clearance_m;
  if (r.arm) c = std::min(c, r.arm->min_clearance_m);
  double f = r.deviation_mean_m / m + 100 * std::max(0.0, margin_m - c) / m;
  // a bent contour with a station that did not converge, or inside an obstacle, or a point out
  // of the arm's reach, is no candidate
  if (r.plan.status != PlanStatus::Reached || (r.arm && r.arm->unreachable >= 0)) f += 100;
  return f;
}

std::size_t FieldTuningProblem::dimension() const {
  return scene_.mode == PlanMode::Contour ? 2 : 3;
}

tune::Bounds FieldTuningProblem::bounds() const {
  return {tune::Vector(dimension(), 0.0), tune::Vector(dimension(), 10000.0)};
}

double FieldTuningProblem::fitness(const double* x, tune::Workspace&) const {
  return plan_scene(scene_, field_from(x)).fitness;
}

FieldParameters FieldTuningProblem::field_from(const double* x) const {
  FieldParameters f = scene_.spec->field;
  if (dimension() == 2) {
    f.k_a = x[0], f.k_o = x[1];
  } else {
    f.k_r = x[0], f.k_a = x[1], f.k_o = x[2];
  }
  return f;
}

void to_json(nlohmann::json& j, const PlanSpec& p) {
  const auto point = [](const std::optional<Vec3>& v) {
    return v ? json_array(*v) : nlohmann::json(nullptr);
  };
  j = {{"mode", to_string(p.mode)},
       {"start_m", point(p.start_m)},
       {"goal_m", point(p.goal_m)},
       {"field", p.field},
       {"descent", p.descent},
       {"obstacles", p.obstacles},
       {"contour_samples", p.contour_samples},
       {"grid_points", p.grid_points}};
}

}  // namespace urtrace
