#pragma once
// `urtrace tune`: the controller gains of a scenario tuned by an optimiser against a contour-error
// fitness (IAE, ISE or MSDAE), every candidate a full MuJoCo rollout.

#include <atomic>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "urtrace/scenario/track.hpp"
#include "urtrace/tune/algorithm.hpp"
#include "urtrace/tune/driver.hpp"
#include "urtrace/tune/run.hpp"

namespace urtrace {

/// Which gains are tuned and in which box; the others keep their base values.
struct GainSpace {
  std::vector<Gain> params{Gain::Kp, Gain::Kd, Gain::Ki};  ///< tuned for every joint, in order
  GainBounds bounds;                                       ///< default: the paper's [0, 10000]
  Gains base;                                              ///< values of the gains not tuned
  /// Put `base` (the scenario's gains, clipped to the bounds) into the initial population.
  bool include_base = false;
  std::size_t dimension() const { return 6 * params.size(); }
  Gains gains_from(const double* x) const;
  /// The decision vector of `g`'s tuned gains, each clipped to its bounds.
  tune::Vector vector_from(const Gains& g) const;
  /// Lower and upper bound of every decision variable, in decision-vector order.
  tune::Bounds box() const;
  /// Error(BadInput) naming `params` or `bounds` (the gain and joint) and the values.
  void validate() const;
  /// The tuned gains' names, in order (for summaries).
  std::vector<std::string> param_names() const;
};

/// How a robust tuning folds a candidate's fitness over the plants: their mean, 95th percentile
/// (nearest rank) or worst.
enum class RobustAggregate { Mean, P95, Worst };
const char* to_string(RobustAggregate aggregate);
/// "mean", "p95" or "worst"; else Error(BadInput) naming the value.
RobustAggregate parse_robust_aggregate(const std::string& name);

/// A robust tuning: every candidate rolled out on the same `members` plants drawn from the
/// scenario's [uncertainty] under `seed`, its fitness their `aggregate`; the best gains then
/// checked on `holdout` plants drawn under `holdout_seed`.
struct RobustTuning {
  RobustAggregate aggregate = RobustAggregate::Mean;
  int members = 8;
  std::uint64_t seed = 1;
  int holdout = 16;
  std::uint64_t holdout_seed = 1001;
  /// Error(BadInput) naming the setting unless members and holdout lie in [1, 1000].
  void validate() const;
};

/// A robust tuning of `members` plants drawn under `seed` with `aggregate` ("mean", "p95" or
/// "worst"), checked on `holdout` plants drawn under `holdout_seed` (default: seed + 1000); the
/// CLI's --robust and the Python module's robust=. Error(BadInput) naming the setting.
RobustTuning robust_tuning(const std::string& aggregate, int members, std::uint64_t seed,
                           int holdout, std::optional<std::uint64_t> holdout_seed = {});

/// Every gain of every joint in [lower, upper] (the CLI's --bounds lo,hi).
GainBounds uniform_gain_bounds(double lower, double upper);

/// The tuning problem: decision vector → gains → one rollout → the named fitness; or, robust,
/// one rollout on each drawn plant (the problem's parts) → their aggregate.
class GainTuningProblem final : public tune::Problem {
 public:
  GainTuningProblem(const Scenario& scenario, const TrackingModel& prepared, Fitness fitness,
                    GainSpace space, std::optional<RobustTuning> robust = {});
  int parts() const override { return plants_.empty() ? 1 : int(plants_.size()); }
  double part_fitness(const double* x, int part, tune::Workspace& workspace) const override;
  double aggregate(const double* values) const override;
  std::size_t dimension() const override { return space_.dimension(); }
  tune::Bounds bounds() const override;
  /// An mjData of the prepared plant.
  std::unique_ptr<tune::Workspace> make_workspace() const override;
  double fitness(const double* x, tune::Workspace& workspace) const override;
  /// The base gains when the space includes them.
  std::vector<tune::Vector> initial_guesses() const override;
  /// rollout_steps_done_on_this_thread()
  long long work_done_on_this_thread() const override;

 private:
  const Scenario& scenario_;
  const TrackingModel& prepared_;
  Fitness fitness_;
  GainSpace space_;
  std::optional<RobustTuning> robust_;
  std::vector<EnsemblePlant> plants_;  // robust: the drawn plants
};

/// A gain tuning: what is tuned against which fitness, and the driver's settings (whose
/// fingerprint tune_gains() fills in).
struct GainTuningRequest {
  tune::TuningRequest tuning;
  Fitness fitness = Fitness::Iae;
  ControllerKind controller = ControllerKind::Pdc;
  GainSpace space;
  std::optional<RobustTuning> robust;
};

/// The tuning the scenario's [tune] table asks for: its fitness, cr, f, seed, params, the box of
/// the controller tuned (the scenario's, or `controller`), and its algorithm or `algorithm`, sized
/// by TuneDefaults::sizing (another algorithm than the scenario's gets its own population at the
/// scenario's budget). A caller then changes single fields (the CLI's options do).
GainTuningRequest gain_tuning_request(const Scenario& scenario, const std::string& algorithm = "",
                                      std::optional<ControllerKind> controller = {});

struct GainTuningResult {
  tune::Tuning tuning;
  Gains gains;    ///< the best gains (the run's best decision vector)
  TrackRun best;  ///< their rollout, with its log (empty if interrupted)
  /// The scenario's own gains' fitness, when it has gains for the controller tuned.
  std::optional<double> hand_fitness;
  nlohmann::json summary;  ///< summary.json (null if interrupted)
  /// Non-empty when the tuned gains are worse than the scenario's own (summary: tuning.warning).
  std::string warning;
  bool interrupted() const { return tuning.run.interrupted; }
};

/// The space tune_gains() searches: the request's, its base the scenario's gains for the
/// controller tuned. Error(BadInput) "include_scenario_gains" when the scenario has none to start
/// from, "robust" when it has no [uncertainty] to draw plants from.
GainSpace tuning_space(const Scenario& scenario, const GainTuningRequest& request);
/// Tunes the scenario's gains: validates the request (Error(BadInput) naming the setting),
/// prepares the track once, runs the one tuning driver (which writes only the checkpoint it is
/// given), then rolls the best gains out once more with a log and the scenario's own gains for
/// comparison. Prints nothing; progress goes to request.tuning.on_progress.
GainTuningResult tune_gains(const Scenario& scenario, const GainTuningRequest& request);

/// Writes a tuning's run directory: history.csv; unless interrupted also gains.toml, log.csv (the
/// best gains' rollout) and summary.json, each atomically.
void write_tuning(const std::filesystem::path& dir, const GainTuningResult& result,
                  ControllerKind controller);

/// What a checkpoint of `scenario` must match besides the algorithm settings: everything the
/// scenario holds (to_json(Scenario), not its text), so an edit of any value between Ctrl-C and
/// resume is refused, in its file or in code.
nlohmann::json scenario_fingerprint(const Scenario& scenario);

/// Gains in the paper's Table 4/5 layout: "diag{a, b, c, d, e, f}".
std::string paper_layout(const Joints& values);

}  // namespace urtrace
