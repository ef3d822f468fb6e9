#pragma once
// The contour-error and effort figures of a rollout (paper eqs. 6-8, Tables 1 and 6), and the
// accumulator a rollout feeds one control step at a time.

#include <string>

#include <nlohmann/json_fwd.hpp>

#include "urtrace/types.hpp"

namespace urtrace {

/// Fitness given to a rollout that did not complete: larger than any completed run's IAE, ISE or
/// MSDAE, and larger the earlier it failed, so optimisers see which failures came closer.
constexpr double kFailedFitness = 1e6;

/// The contour-error fitness functions of the paper (eqs. 6-8).
enum class Fitness { Iae, Ise, Msdae };
const char* to_string(Fitness fitness);  ///< "iae", "ise", "msdae"
/// The fitness named `name` (as to_string gives it); else Error(BadInput) naming the value.
Fitness parse_fitness(const std::string& name);

/// Contour-error and effort figures of one rollout.
struct Metrics {
  double iae = 0;    ///< ∫|e_c| dt [m·s]
  double ise = 0;    ///< ∫e_c² dt [m²·s]
  double msdae = 0;  ///< mean|e_c| + std|e_c| + max|e_c| [m]
  double ec_max_m = 0, ec_mean_m = 0, ec_std_m = 0;
  Joints tau_mean_abs_Nm = Joints::Zero();         ///< mean |τ| per joint
  Joints joint_speed_max_rad_s = Joints::Zero();   ///< max |q̇| per joint
  Joints tracking_error_max_rad = Joints::Zero();  ///< max |q_ref − q| per joint
  int steps = 0;
  double fitness(Fitness f) const;  ///< the value of fitness `f`
};

/// Every figure of `metrics` under its field's name.
void to_json(nlohmann::json& j, const Metrics& metrics);

/// Sums of one rollout, step by step; allocation-free.
class MetricsAccumulator {
 public:
  /// One control step: the contour error, the torques applied, the measured speeds and the
  /// tracking error of the joints.
  void add(double ec_m, const Joints& tau, const Joints& dq, const Joints& tracking_error) {
    sum_abs_ += ec_m;
    sum_sq_ += ec_m * ec_m;
    ec_max_ = ec_m > ec_max_ ? ec_m : ec_max_;
    tau_abs_sum_ += tau.cwiseAbs();
    speed_max_ = speed_max_.cwiseMax(dq.cwiseAbs());
    tracking_max_ = tracking_max_.cwiseMax(tracking_error.cwiseAbs());
  }
  /// The figures after `steps` steps of dt_s of a rollout planned for `planned` steps. A rollout
  /// that did not complete gets kFailedFitness·(2 − steps/planned) for IAE, ISE and MSDAE.
  Metrics finish(bool completed, int steps, int planned, double dt_s) const;

 private:
  double sum_abs_ = 0, sum_sq_ = 0, ec_max_ = 0;
  Joints tau_abs_sum_ = Joints::Zero(), speed_max_ = Joints::Zero(), tracking_max_ = Joints::Zero();
};

}  // namespace urtrace
