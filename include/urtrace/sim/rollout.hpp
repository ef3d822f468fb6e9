#pragma once
// The closed loop: a MuJoCo plant driven by a Controller at the model's timestep, torques
// saturated at the robot's limits, divergence and joint-limit detection, online metrics and an
// optional preallocated log. One mjData per rollout; nothing allocates inside the loop.

#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "urtrace/control/controllers.hpp"
#include "urtrace/path/contour.hpp"

namespace urtrace {

enum class RolloutStatus { Completed, Diverged, LimitViolated };
const char* to_string(RolloutStatus status);

/// Fitness given to a rollout that did not complete: larger than any completed run's IAE, ISE or
/// MSDAE, and larger the earlier it failed, so optimisers see which failures came closer.
constexpr double kFailedFitness = 1e6;

/// Contour-error and effort figures of one rollout (paper eqs. 6-8, Tables 1 and 6).
struct Metrics {
  double iae = 0;    ///< ∫|e_c| dt [m·s]
  double ise = 0;    ///< ∫e_c² dt [m²·s]
  double msdae = 0;  ///< mean|e_c| + std|e_c| + max|e_c| [m]
  double ec_max_m = 0, ec_mean_m = 0, ec_std_m = 0;
  Joints tau_mean_abs_Nm = Joints::Zero();         ///< mean |τ| per joint
  Joints joint_speed_max_rad_s = Joints::Zero();   ///< max |q̇| per joint
  Joints tracking_error_max_rad = Joints::Zero();  ///< max |q_ref − q| per joint
  int steps = 0;
  /// Value of the named fitness ("iae", "ise", "msdae").
  double fitness(const std::string& name) const;
};

struct RolloutSettings {
  double settle_s = 0.5;                ///< time simulated after the reference ends
  double divergence_error_rad = 0.5;    ///< |q_ref − q| beyond which the run has diverged
  double divergence_speed_factor = 10;  ///< |q̇| beyond this × the speed limit: diverged
  /// Error(BadInput) naming the field and the value unless every setting is in its range.
  void validate() const;
};

/// Column names of the log (SI units in the names), one row per control step.
const std::vector<std::string>& log_columns();

/// A preallocated row-major table of log_columns() × steps.
struct RolloutLog {
  std::vector<double> values;
  int rows = 0;
  void reserve(int steps);
  const double* row(int i) const { return values.data() + std::size_t(i) * log_columns().size(); }
};

struct RolloutResult {
  RolloutStatus status = RolloutStatus::Completed;
  Metrics metrics;
  double end_time_s = 0;  ///< time at which the run ended (early if it failed)
  std::string detail;     ///< what failed, where
};

/// Number of control steps of a rollout over `reference` with `settings`.
int rollout_steps(const Reference& reference, const RolloutSettings& settings);

/// Runs the closed loop from rest at the reference's first sample. `data` is reset first; `log`
/// (optional) must have been reserved for rollout_steps() rows. The contour error is the distance
/// of MuJoCo's flange site from `contour` (0 without one).
RolloutResult rollout(const mjModel& model, mjData& data, const RobotModel& robot,
                      const Reference& reference, const Contour* contour, Controller& controller,
                      const RolloutSettings& settings, RolloutLog* log = nullptr);

}  // namespace urtrace
