#pragma once
// A planning scene ready to plan in: the mode, the start and goal (points, or configurations for
// the whole arm), the contour to follow, the obstacles, checked once; planning it with any field
// intensities; the fitness of a plan, and the problem that tunes the intensities. No files.

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "urtrace/plan/potential_field.hpp"
#include "urtrace/tune/problem.hpp"

namespace urtrace {

enum class PlanMode { Point, WholeArm, Contour };
/// Every mode, in the order messages list them; a new mode goes here, into to_string, and into
/// make_scene's and plan_scene's switches (which -Wswitch names).
inline constexpr PlanMode kPlanModes[] = {PlanMode::Point, PlanMode::WholeArm, PlanMode::Contour};
const char* to_string(PlanMode mode);
/// "point", "whole-arm" or "contour"; else Error(BadInput) naming the value and the known ones.
PlanMode parse_plan_mode(const std::string& name);

/// A scenario's [plan] table and [[obstacles]]: what `urtrace plan` plans.
struct PlanSpec {
  PlanMode mode = PlanMode::Point;
  std::optional<Vec3> start_m, goal_m;
  FieldParameters field;
  DescentSettings descent;
  std::vector<Obstacle> obstacles;
  int contour_samples = 400;  ///< contour mode: points of the bent contour
  int grid_points = 81;       ///< potential.csv: points per side of the grid
};

/// {mode, start_m, goal_m (null where absent), field, descent, obstacles, contour_samples,
/// grid_points}.
void to_json(nlohmann::json& j, const PlanSpec& spec);

/// The scene fixed for every planning call of a run (and of a tuning).
struct PlanScene {
  PlanMode mode = PlanMode::Point;
  const PlanSpec* spec = nullptr;  ///< outlives the scene
  Vec3 start = Vec3::Zero(), goal = Vec3::Zero();
  Joints q_start = Joints::Zero(), q_goal = Joints::Zero();  ///< whole arm
  std::optional<Contour> contour;                            ///< contour mode
  const RobotModel* robot = nullptr;      ///< whole arm, and the arm along a bent contour
  Mat3 tool_rotation = Mat3::Identity();  ///< contour mode: the tool along the bent contour
  Joints contour_seed = Joints::Zero();   ///< contour mode: the IK seed of its first point
};

/// What the scene is built from besides the spec: the robot and tool orientation (whole arm),
/// a fixed start configuration, the contour (contour mode).
struct SceneInputs {
  std::string robot = "ur5";
  Mat3 tool_rotation = Mat3::Identity();
  std::optional<Joints> start_q;
  std::optional<Contour> contour;
};

/// Checks and builds the scene of `spec` in `mode`: a start, goal or arm configuration inside an
/// obstacle, or a goal out of reach, is Error(Infeasible) naming it; missing inputs BadInput.
PlanScene make_scene(const PlanSpec& spec, PlanMode mode, const SceneInputs& inputs);

/// A plan of the scene with intensities `field` and its fitness.
struct ScenePlan {
  PlanResult plan;
  ContourFollowResult contour;  ///< contour mode
  double fitness = 0;
};
ScenePlan plan_scene(const PlanScene& scene, const FieldParameters& field);

/// The APF fitness minimised by tuning (documented in docs/planning.md and every summary):
/// point and whole-arm: L/L0 + 0.1·turning/π + 100·max(0, margin − c_min)/margin, plus 10 +
/// 10·e/L0 if the goal is not reached (L path length, L0 straight distance, c_min the smallest
/// clearance, e the final error); contour: deviation_mean/margin + 100·max(0, margin −
/// c_min)/margin, c_min the smaller of the tool's and the whole arm's clearance along the bent
/// contour, plus 100 unless every station converged outside the obstacles and every point is in
/// reach.
double apf_fitness(const PlanResult& plan, double straight_m, double margin_m);
double contour_fitness(const ContourFollowResult& result, double margin_m);

/// The field and descent settings the whole-arm planner runs with for a [plan]: the Khatib field
/// (with the GNRON factor) and joint-space steps of 5 × step_m (at most 0.02 rad), the goal
/// reached within 1e-3 rad.
struct ArmPlanSettings {
  FieldParameters field;
  JointDescentSettings descent;
};
ArmPlanSettings whole_arm_settings(const PlanSpec& plan);

/// Tuning the intensities of a scene's field in [0, 10 000]: (k_r, k_a, k_o), or (k_a, k_o) for
/// the contour field; the fitness of a vector is plan_scene()'s.
class FieldTuningProblem final : public tune::Problem {
 public:
  explicit FieldTuningProblem(const PlanScene& scene) : scene_(scene) {}
  std::size_t dimension() const override;
  tune::Bounds bounds() const override;
  double fitness(const double* x, tune::Workspace& workspace) const override;
  /// The scene's field with the intensities of x.
  FieldParameters field_from(const double* x) const;

 private:
  const PlanScene& scene_;
};

}  // namespace urtrace
