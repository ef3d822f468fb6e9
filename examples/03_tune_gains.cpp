// Example 03: tune PDC-PID gains by differential evolution against the IAE.
//
// The paper's DE/rand/1/bin with a small budget (12 × 6 evaluations, each a full MuJoCo rollout)
// on the paper's line, through urtrace's one tuning driver; progress arrives through a callback.
// It prints the tuned gains' IAE next to the scenario's hand gains'.

#include <cstdio>

#include "urtrace/scenario/tuning.hpp"

using namespace urtrace;

int main() {
  const Scenario scenario = load_scenario("paper-linear");

  // the scenario's [tune] table (fitness, box, cr, f), then a smaller budget
  GainTuningRequest request = gain_tuning_request(scenario, "de", ControllerKind::Pdc);
  request.fitness = Fitness::Iae;
  request.tuning.settings.np = 12;
  request.tuning.settings.generations = 5;
  request.tuning.settings.seed = 7;
  request.tuning.threads = 2;
  // no checkpoint: the tuning runs in memory only
  request.tuning.on_progress = [](const tune::Progress& p) {
    std::printf("generation %d/%d: best %.4g, %.0f evaluations/s\n", p.record.generation,
                p.generations, p.record.best, p.evaluations_per_s);
  };

  const GainTuningResult result = tune_gains(scenario, request);
  const double hand = result.hand_fitness.value();  // paper-linear has PDC gains
  std::printf("best IAE %.4g m s against the hand gains' %.4g; kp of joint 2 %.0f\n",
              result.tuning.run.best_f, hand, result.gains.kp[1]);
  // a seed gives one result: the budget was spent, and the best is finite
  const bool ok = result.tuning.run.evaluations == request.tuning.settings.budget() &&
                  result.tuning.run.best_f > 0 && result.tuning.run.best_f < 1e-3;
  return ok ? 0 : 1;
}
