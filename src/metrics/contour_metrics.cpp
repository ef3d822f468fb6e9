#include "urtrace/metrics/contour_metrics.hpp"

#include <algorithm>
#include <cmath>

#include "urtrace/error.hpp"
#include "urtrace/io/json.hpp"

namespace urtrace {

const char* to_string(Fitness f) {
  switch (f) {
    case Fitness::Iae:
      return "iae";
    case Fitness::Ise:
      return "ise";
    case Fitness::Msdae:
      return "msdae";
  }
  return "unknown";
}

Fitness parse_fitness(const std::string& name) {
  for (Fitness f : {Fitness::Iae, Fitness::Ise, Fitness::Msdae})
    if (name == to_string(f)) return f;
  throw_bad_setting("fitness", "unknown fitness '" + name + "' (known: iae, ise, msdae)");
}

double Metrics::fitness(Fitness f) const {
  return f == Fitness::Iae ? iae : f == Fitness::Ise ? ise : msdae;
}

Metrics MetricsAccumulator::finish(bool completed, int steps, int planned, double dt) const {
  Metrics mt;
  mt.steps = steps;
  const double n = std::max(steps, 1);
  mt.ec_max_m = ec_max_;
  mt.ec_mean_m = sum_abs_ / n;
  mt.ec_std_m = std::sqrt(std::max(0.0, sum_sq_ / n - mt.ec_mean_m * mt.ec_mean_m));
  mt.tau_mean_abs_Nm = tau_abs_sum_ / n;
  mt.joint_speed_max_rad_s = speed_max_;
  mt.tracking_error_max_rad = tracking_max_;
  if (completed) {
    mt.iae = sum_abs_ * dt;                               // paper eq. (6)
    mt.ise = sum_sq_ * dt;                                // paper eq. (7)
    mt.msdae = mt.ec_mean_m + mt.ec_std_m + mt.ec_max_m;  // paper eq. (8)
  } else {
    // worse than any completed run, and worse the earlier the failure
    const double penalty = kFailedFitness * (2.0 - double(steps) / planned);
    mt.iae = mt.ise = mt.msdae = penalty;
  }
  return mt;
}

void to_json(nlohmann::json& j, const Metrics& m) {
  j = {{"iae", m.iae},
       {"ise", m.ise},
       {"msdae", m.msdae},
       {"ec_max_m", m.ec_max_m},
       {"ec_mean_m", m.ec_mean_m},
       {"ec_std_m", m.ec_std_m},
       {"tau_mean_abs_Nm", json_array(m.tau_mean_abs_Nm)},
       {"joint_speed_max_rad_s", json_array(m.joint_speed_max_rad_s)},
       {"tracking_error_max_rad", json_array(m.tracking_error_max_rad)},
       {"steps", m.steps}};
}

}  // namespace urtrace
