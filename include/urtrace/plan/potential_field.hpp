#pragma once
// Artificial potential fields: the paper's planar field (eqs. 9-14: repulsion from the start k_r,
// attraction to the goal k_a, repulsion from obstacles k_o), Khatib's bounded-range repulsion with
// the GNRON fix, gradient descent with local-minimum detection and escape, a whole-arm field in
// joint space, and a contour-following field. Expected outcomes are PlanStatus values.

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "urtrace/path/contour.hpp"
#include "urtrace/plan/obstacles.hpp"
#include "urtrace/robot/kinematics.hpp"

namespace urtrace {

/// How a plan ended. NotConverged: contour mode, a station whose equilibrium was not solved to
/// DescentSettings::equilibrium_tolerance_m (the detail names the station).
enum class PlanStatus { Reached, LocalMinimum, Collision, MaxIterations, NotConverged };
const char* to_string(PlanStatus status);

/// The repulsive potential of the obstacles.
/// The repulsive terms are multiplied by ρ_g^n (the GNRON fix; n = FieldParameters::gnron_n, 0 for
/// the paper's literal form).
enum class FieldKind {
  Paper,   ///< U_r = k_r/ρ_s, U_o = k_o/ρ, ρ the distance to the obstacle's centre (eqs. 12, 14)
  Khatib,  ///< U_o = ½ k_o (1/d − 1/d0)² for d < d0, d the distance to the surface (FIRAS)
};
const char* to_string(FieldKind kind);

/// Intensities and shape of a field.
struct FieldParameters {
  FieldKind kind = FieldKind::Paper;
  double k_r = 1829, k_a = 4230, k_o = 2389;  ///< paper Table 7
  double influence_m = 0.15;                  ///< d0 of the Khatib field
  double gnron_n = 2;  ///< exponent n of ρ_g^n on the repulsive terms (0: none)
  /// Error(BadInput) naming the field and the value unless every setting is in its range.
  /// Intensities in [0, 1e12] and gnron_n in [0, 8] (beyond them the field overflows).
  void validate() const;
};

/// {kind, k_r, k_a, k_o, influence_m, gnron_n}.
void to_json(nlohmann::json& j, const FieldParameters& field);

/// Settings of the descent.
struct DescentSettings {
  double step_m = 0.002;       ///< length of one step [m] (whole arm: [rad])
  double tolerance_m = 0.004;  ///< goal reached within this distance
  int max_iterations = 5000;
  double margin_m = 0.02;  ///< clearance below which a path counts as unsafe
  int stall_window = 60;   ///< steps over which progress is measured
  int escapes = 8;         ///< random-walk escapes tried at a local minimum
  int escape_steps = 40;   ///< steps of one random walk
  /// Contour mode: the repulsion acts across the contour's tangent (false) or only along the base
  /// z axis (true: the tool is lifted over obstacles, which keeps the base angle's progress).
  bool lift_only = false;
  /// Contour mode: each station's equilibrium F(x) = k_a (x − c) + P ∇U(x) = 0 is solved until
  /// |F|/k_a ≤ this [m] (the displacement the attraction alone would need to cancel |F|).
  double equilibrium_tolerance_m = 1e-7;
  int equilibrium_max_iterations = 200;  ///< solver iterations allowed per station
  unsigned long long seed = 1;           ///< of the random walks
  /// Error(BadInput) naming the field and the value unless every setting is in its range.
  void validate() const;
};

/// Every setting under its field's name.
void to_json(nlohmann::json& j, const DescentSettings& settings);

/// Settings of the whole-arm descent, which runs in joint space: its steps and its goal tolerance
/// are joint-space distances.
struct JointDescentSettings {
  double step_rad = 0.01;       ///< length of one step in joint space [rad]
  double tolerance_rad = 1e-3;  ///< goal reached within this joint-space distance [rad]
  int max_iterations = 5000;
  double margin_m = 0.02;       ///< the arm's clearance below which a path counts as unsafe [m]
  int stall_window = 60;        ///< steps over which progress is measured
  int escapes = 8;              ///< random-walk escapes tried at a local minimum
  int escape_steps = 40;        ///< steps of one random walk
  unsigned long long seed = 1;  ///< of the random walks
  /// Error(BadInput) naming the field and the value unless every setting is in its range.
  void validate() const;
};

/// A planned path and its figures.
struct PlanResult {
  PlanStatus status = PlanStatus::MaxIterations;
  std::vector<Vec3> points;         ///< the path (flange positions in whole-arm mode)
  std::vector<Joints> q;            ///< whole-arm mode: the joint path
  std::vector<double> clearance_m;  ///< at every point
  double length_m = 0;
  double min_clearance_m = 0;
  double final_error_m = 0;  ///< distance from the last point to the goal
  double turning_rad = 0;    ///< sum of the turning angles along the path (smoothness)
  int iterations = 0;
  int escapes_used = 0;
  double planning_s = 0;
  std::string detail;
};

/// The potential of the point field at p (paper eq. 9: start, goal and obstacle terms).
double point_potential(const FieldParameters& f, const Vec3& start, const Vec3& goal,
                       const std::vector<Obstacle>& obstacles, const Vec3& p);

/// Gradient descent of the point field from start to goal.
PlanResult plan_point(const FieldParameters& field, const DescentSettings& settings,
                      const Vec3& start, const Vec3& goal, const std::vector<Obstacle>& obstacles);

/// Smallest signed distance from p to any obstacle (infinity without obstacles).
double point_clearance(const std::vector<Obstacle>& obstacles, const Vec3& p);

/// Smallest signed distance from any capsule of the arm at q to any obstacle (the arm's clearance,
/// computed from geometry alone, independently of the planner).
double arm_clearance(const RobotModel& robot, const Joints& q,
                     const std::vector<Obstacle>& obstacles);

/// The whole arm's clearance along a tool path: IK at every point with the tool rotation `R`,
/// each time the solution nearest the previous one from `seed` (as a tracked contour's reference
/// chooses them), and arm_clearance() of each configuration. `unreachable` is the first point
/// without a solution (-1 if none; the clearance then covers the points before it).
struct ToolPathClearance {
  double min_clearance_m = INFINITY;
  int at = -1;           ///< the point of the smallest clearance
  int unreachable = -1;  ///< the first point out of reach
  int obstacle = -1;     ///< the obstacle nearest the arm at `at`
};
ToolPathClearance tool_path_arm_clearance(const RobotModel& robot, const Mat3& R,
                                          const std::vector<Vec3>& points, const Joints& seed,
                                          const std::vector<Obstacle>& obstacles);

/// Whole-arm planning in joint space from q_start to q_goal: attraction towards q_goal, repulsion
/// (Khatib, range influence_m) from the obstacles acting on the closest point of every link's
/// capsule, mapped to the joints through that point's positional Jacobian.
PlanResult plan_whole_arm(const RobotModel& robot, const FieldParameters& field,
                          const JointDescentSettings& settings, const Joints& q_start,
                          const Joints& q_goal, const std::vector<Obstacle>& obstacles);

/// Contour following: an attraction point moving along `contour` pulls the tool while obstacles
/// repel it; the result is the bent contour, one point per station (samples + 1 points).
///
/// At station c (tangent t) the point is the equilibrium F(x) = k_a (x − c) + P ∇U(x) = 0, U the
/// Khatib repulsion (range influence_m). Across (lift_only false): P = I − t tᵀ and x − c ⊥ t, a
/// damped Newton iteration in that plane (central finite-difference Jacobian, backtracking on |F|,
/// each trial point corrected by a scalar root along the stiff direction out of the nearest
/// obstacle; steps shorter than half the clearance so that no step enters an obstacle). Lift: P =
/// e_z e_zᵀ and x = c + h e_z, a scalar root bracketed and then found by Newton safeguarded by
/// bisection. Each station starts from the previous station's displacement. plan.iterations counts
/// the solver's iterations over all stations. Throws Error(BadInput) if k_a is not positive.
struct ContourFollowResult {
  PlanResult plan;
  /// The whole arm along the bent contour (tool_path_arm_clearance), where the scene has a robot;
  /// the contour fitness holds it to the margin as it holds the tool.
  std::optional<ToolPathClearance> arm;
  double deviation_max_m = 0, deviation_mean_m = 0;  ///< distance of the path from the contour
  double equilibrium_residual_max_m = 0;             ///< worst |F|/k_a over the stations [m]
  double equilibrium_tolerance_m = 0;                ///< the tolerance it was solved to [m]
  int equilibrium_iterations_max = 0;                ///< most solver iterations one station needed
};
ContourFollowResult follow_contour(const FieldParameters& field, const DescentSettings& settings,
                                   const Contour& contour, const std::vector<Obstacle>& obstacles,
                                   int samples);

}  // namespace urtrace
