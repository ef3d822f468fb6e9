#include "urtrace/scenario/tuning.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/io/json.hpp"
#include "urtrace/io/run_directory.hpp"
#include "urtrace/metrics/statistics.hpp"
#include "urtrace/sim/rollout.hpp"

namespace urtrace {
namespace {

std::string num(double v) {
  return format_number(v, 4);
}

// the criteria that were set (a summary holds only finite numbers, never null)
nlohmann::json criteria_json(const tune::StopCriteria& c) {
  nlohmann::json j = {{"stall_tolerance", c.stall_tolerance}};
  if (c.target_fitness) j["target_fitness"] = *c.target_fitness;
  if (c.max_seconds > 0) j["max_seconds"] = c.max_seconds;
  if (c.stall_generations > 0) j["stall_generations"] = c.stall_generations;
  return j;
}

}  // namespace

Gains GainSpace::gains_from(const double* x) const {
  Gains g = base;
  for (std::size_t p = 0; p < params.size(); ++p) {
    Joints& row = gain_row(g, params[p]);
    for (int j = 0; j < 6; ++j) row[j] = x[6 * p + j];
  }
  return g;
}

tune::Vector GainSpace::vector_from(const Gains& g) const {
  const tune::Bounds b = box();
  tune::Vector x;
  for (Gain p : params)
    for (int j = 0; j < 6; ++j) {
      const std::size_t i = x.size();
      x.push_back(std::clamp(gain_row(g, p)[j], b.lower[i], b.upper[i]));
    }
  return x;
}

tune::Bounds GainSpace::box() const {
  tune::Bounds b;
  for (Gain p : params)
    for (int j = 0; j < 6; ++j) {
      b.lower.push_back(gain_row(bounds.lower, p)[j]);
      b.upper.push_back(gain_row(bounds.upper, p)[j]);
    }
  return b;
}

std::vector<std::string> GainSpace::param_names() const {
  std::vector<std::string> names;
  for (Gain p : params) names.push_back(to_string(p));
  return names;
}

void GainSpace::validate() const {
  if (params.empty())
    throw_bad_setting("params", "params: at least one of kp, kd, ki must be tuned");
  for (std::size_t i = 0; i < params.size(); ++i)
    for (std::size_t k = 0; k < i; ++k)
      if (params[i] == params[k])
        throw_bad_setting("params",
                          "params: " + std::string(to_string(params[i])) + " is named twice");
  const tune::Bounds b = box();
  for (std::size_t i = 0; i < b.lower.size(); ++i) {
    const std::string what =
        std::string(to_string(params[i / 6])) + " of joint " + std::to_string(i % 6 + 1);
    if (!(b.lower[i] >= 0) || !std::isfinite(b.upper[i]))
      throw_bad_setting("bounds", "bounds: " + what +
                                      " must lie in a finite box with lower bound >= 0, got [" +
                                      num(b.lower[i]) + ", " + num(b.upper[i]) + "]");
    if (!(b.lower[i] < b.upper[i]))
      throw_bad_setting("bounds", "bounds: the lower bound " + num(b.lower[i]) + " of " + what +
                                      " must lie below its upper bound " + num(b.upper[i]));
  }
}

const char* to_string(RobustAggregate a) {
  switch (a) {
    case RobustAggregate::Mean:
      return "mean";
    case RobustAggregate::P95:
      return "p95";
    case RobustAggregate::Worst:
      return "worst";
  }
  return "unknown";
}

RobustAggregate parse_robust_aggregate(const std::string& name) {
  for (RobustAggregate a : {RobustAggregate::Mean, RobustAggregate::P95, RobustAggregate::Worst})
    if (name == to_string(a)) return a;
  throw_bad_setting("robust", "robust: mean, p95 or worst, got '" + name + "'");
}

void RobustTuning::validate() const {
  if (!(members >= 1 && members <= 1000))
    throw_bad_setting("ensemble",
                      "ensemble: the plants of a robust tuning must number 1-1000, "
                      "got " +
                          std::to_string(members));
  if (!(holdout >= 1 && holdout <= 1000))
    throw_bad_setting("holdout", "holdout: the held-out plants must number 1-1000, got " +
                                     std::to_string(holdout));
}

RobustTuning robust_tuning(const std::string& aggregate, int members, std::uint64_t seed,
                           int holdout, std::optional<std::uint64_t> holdout_seed) {
  RobustTuning rt;
  rt.aggregate = parse_robust_aggregate(aggregate);
  rt.members = members;
  rt.seed = seed;
  rt.holdout = holdout;
  rt.holdout_seed = holdout_seed.value_or(seed + 1000);
  rt.validate();
  return rt;
}

GainBounds uniform_gain_bounds(double lower, double upper) {
  GainBounds b;
  for (Gains* g : {&b.lower, &b.upper}) {
    const double v = g == &b.lower ? lower : upper;
    g->kp.setConstant(v), g->kd.setConstant(v), g->ki.setConstant(v);
  }
  return b;
}

GainTuningProblem::GainTuningProblem(const Scenario& scenario, const TrackingModel& prepared,
                                     Fitness fitness, GainSpace space,
                                     std::optional<RobustTuning> robust)
    : scenario_(scenario),
      prepared_(prepared),
      fitness_(fitness),
      space_(std::move(space)),
      robust_(robust) {
  space_.validate();
  if (robust_) {
    robust_->validate();
    for (int k = 0; k < robust_->members; ++k)
      plants_.push_back(
          ensemble_plant(prepared, scenario, draw_plant(scenario.uncertainty, robust_->seed, k)));
  }
}

tune::Bounds GainTuningProblem::bounds() const {
  return space_.box();
}

namespace {

struct RolloutWorkspace final : tune::Workspace {
  MjDataPtr data;
  std::vector<MjDataPtr> plants;  // robust: one for each drawn plant
  std::vector<double> values;
};

}  // namespace

std::unique_ptr<tune::Workspace> GainTuningProblem::make_workspace() const {
  auto w = std::make_unique<RolloutWorkspace>();
  w->data = make_data(*prepared_.model);
  for (const EnsemblePlant& p : plants_) w->plants.push_back(make_data(*p.model));
  w->values.resize(plants_.size());
  return w;
}

double GainTuningProblem::part_fitness(const double* x, int part,
                                       tune::Workspace& workspace) const {
  if (plants_.empty()) return fitness(x, workspace);
  auto& w = static_cast<RolloutWorkspace&>(workspace);
  const EnsemblePlant& plant = plants_.at(std::size_t(part));
  auto controller = make_controller(prepared_.controller, *prepared_.robot, prepared_.reference,
                                    space_.gains_from(x), scenario_.controller_options);
  const RolloutResult r =
      rollout(*plant.model, *w.plants[std::size_t(part)], *prepared_.robot, prepared_.reference,
              &prepared_.contour, *controller, scenario_.rollout, nullptr,
              plant.interface ? &*plant.interface : nullptr);
  return r.metrics.fitness(fitness_);
}

double GainTuningProblem::aggregate(const double* values) const {
  if (plants_.empty()) return values[0];
  std::vector<double> v(values, values + plants_.size());
  switch (robust_->aggregate) {
    case RobustAggregate::Mean: {
      double sum = 0;
      for (double f : v) sum += f;
      return sum / double(v.size());
    }
    case RobustAggregate::P95:
      return nearest_rank(std::move(v), 0.95);
    case RobustAggregate::Worst:
      return *std::max_element(v.begin(), v.end());
  }
  return v[0];
}

double GainTuningProblem::fitness(const double* x, tune::Workspace& workspace) const {
  auto& w = static_cast<RolloutWorkspace&>(workspace);
  if (!plants_.empty()) {
    for (int k = 0; k < parts(); ++k)
      w.values[std::size_t(k)] = tune::sanitize_fitness(part_fitness(x, k, workspace));
    return aggregate(w.values.data());
  }
  const Gains g = space_.gains_from(x);
  auto controller = make_controller(prepared_.controller, *prepared_.robot, prepared_.reference, g,
                                    scenario_.controller_options);
  const RolloutResult r = rollout(prepared_, *w.data, *controller, scenario_.rollout);
  return r.metrics.fitness(fitness_);
}

std::vector<tune::Vector> GainTuningProblem::initial_guesses() const {
  if (!space_.include_base) return {};
  return {space_.vector_from(space_.base)};
}

long long GainTuningProblem::work_done_on_this_thread() const {
  return rollout_steps_done_on_this_thread();
}

std::string paper_layout(const Joints& v) {
  std::string s = "diag{";
  for (int j = 0; j < 6; ++j) s += (j ? ", " : "") + num(v[j]);
  return s + "}";
}

nlohmann::json scenario_fingerprint(const Scenario& s) {
  return s;
}

GainTuningRequest gain_tuning_request(const Scenario& s, const std::string& algorithm,
                                      std::optional<ControllerKind> controller) {
  const TuneDefaults& d = s.tune;
  GainTuningRequest r;
  tune::AlgorithmSettings& a = r.tuning.settings;
  a.algorithm = algorithm.empty() ? d.algorithm : algorithm;
  const tune::Sizing size = d.sizing(a.algorithm);
  a.np = size.np, a.generations = size.generations;
  a.cr = d.cr, a.f = d.f, a.seed = d.seed;
  r.fitness = d.fitness;
  r.controller = controller.value_or(s.controller);
  r.space.bounds = d.bounds_for(r.controller);
  r.space.params = d.params;
  return r;
}

GainSpace tuning_space(const Scenario& scenario, const GainTuningRequest& req) {
  GainSpace space = req.space;
  const auto it = scenario.gains.find(req.controller);
  if (it != scenario.gains.end()) space.base = it->second;
  if (space.include_base && it == scenario.gains.end())
    throw_bad_setting("include_scenario_gains",
                      "include_scenario_gains: scenario '" + scenario.name + "' has no [gains." +
                          to_string(req.controller) + "] table to start from");
  if (req.robust && !scenario.has_uncertainty)
    throw_bad_setting("robust", "robust: scenario '" + scenario.name +
                                    "' has no [uncertainty] table to draw its plants from (an "
                                    "empty one takes the defaults)");
  return space;
}

GainTuningResult tune_gains(const Scenario& scenario, const GainTuningRequest& req) {
  // every setting is checked before anything runs
  req.tuning.validate();
  req.space.validate();

  const TrackingModel prepared = prepare_track(scenario, req.controller);
  const GainSpace space = tuning_space(scenario, req);
  const auto it = scenario.gains.find(req.controller);
  GainTuningProblem problem(scenario, prepared, req.fitness, space, req.robust);

  tune::TuningRequest tuning = req.tuning;
  tuning.fingerprint = {{"scenario", scenario_fingerprint(scenario)},
                        {"controller", to_string(req.controller)},
                        {"fitness", to_string(req.fitness)},
                        {"params", space.param_names()},
                        {"bounds", {space.box().lower, space.box().upper}},
                        {"base_gains", space.base},
                        {"include_scenario_gains", space.include_base}};
  if (req.robust)
    tuning.fingerprint["robust"] = {{"aggregate", to_string(req.robust->aggregate)},
                                    {"members", req.robust->members},
                                    {"seed", req.robust->seed}};
  GainTuningResult out;
  out.tuning = tune::run_tuning(problem, tuning);
  if (out.tuning.worker || out.interrupted()) return out;  // an MPI worker rank holds no result

  // the best gains, rolled out once more with a log; and the hand gains for comparison
  const tune::RunResult& run = out.tuning.run;
  out.gains = space.gains_from(run.best_x.data());
  out.best = run_track(prepared, scenario, out.gains, true);
  nlohmann::json hand = nullptr;
  if (it != scenario.gains.end()) {
    // on the same plants as the tuned gains: a robust tuning's own fitness of them
    if (req.robust) {
      GainSpace hand_space = space;
      hand_space.base = it->second;
      GainTuningProblem hand_problem(scenario, prepared, req.fitness, hand_space, req.robust);
      const auto workspace = hand_problem.make_workspace();
      out.hand_fitness = tune::sanitize_fitness(
          hand_problem.fitness(hand_space.vector_from(it->second).data(), *workspace));
    } else {
      out.hand_fitness =
          run_track(prepared, scenario, it->second, false).result.metrics.fitness(req.fitness);
    }
    hand = {{"gains", it->second}, {"fitness", *out.hand_fitness}};
  }

  // a tuning that ends worse than where the user started says so
  if (out.hand_fitness && run.best_f > *out.hand_fitness)
    out.warning = "the tuned gains' " + std::string(to_string(req.fitness)) + " " +
                  format_number(run.best_f, 4) + " is worse than the scenario's own gains' " +
                  format_number(*out.hand_fitness, 4) +
                  ": give the tuner more generations, or start it from the scenario's gains "
                  "(--include-scenario-gains)";

  nlohmann::json j = track_summary(scenario, prepared, out.gains, "tuned", out.best);
  j["tuning"] = {
      {"algorithm", out.tuning.algorithm},
      {"seed", req.tuning.settings.seed},
      {"fitness", to_string(req.fitness)},
      {"best_fitness", run.best_f},
      {"tuned_params", space.param_names()},
      {"bounds", space.bounds},
      {"threads", out.tuning.threads},
      {"ranks", out.tuning.ranks},
      {"evaluations", run.evaluations},
      {"generations", run.history.back().generation},
      {"elapsed_s", run.elapsed_s},
      {"evaluations_per_s", run.elapsed_s > 0 ? double(run.evaluations) / run.elapsed_s : 0.0},
      {"hand_gains", hand},
      {"beats_hand_gains", out.hand_fitness ? nlohmann::json(run.best_f <= *out.hand_fitness)
                                            : nlohmann::json(nullptr)},
      {"include_scenario_gains", space.include_base},
      {"stop_reason", tune::to_string(run.stop_reason)},
      {"stop_detail", run.stop_detail},
      {"stop_criteria", criteria_json(req.tuning.criteria)},
      {"resumed", req.tuning.resume}};
  if (!out.warning.empty()) j["tuning"]["warning"] = out.warning;
  if (req.robust) {
    // the best gains (and the scenario's) on plants the tuning never saw
    const RobustTuning& rt = *req.robust;
    const int threads = std::max(1, out.tuning.threads);
    nlohmann::json held = {
        {"tuned", ensemble_json(run_ensemble(prepared, scenario, out.gains, rt.holdout,
                                             rt.holdout_seed, threads),
                                scenario.uncertainty)}};
    if (it != scenario.gains.end())
      held["scenario_gains"] = ensemble_json(
          run_ensemble(prepared, scenario, it->second, rt.holdout, rt.holdout_seed, threads),
          scenario.uncertainty);
    for (auto& [who, e] : held.items()) e.erase("plants");  // their draws are in ensemble runs
    j["robust"] = {{"aggregate", to_string(rt.aggregate)},
                   {"members", rt.members},
                   {"rollouts", run.evaluations * rt.members},
                   {"seed", rt.seed},
                   {"holdout", rt.holdout},
                   {"holdout_seed", rt.holdout_seed},
                   {"held_out", held}};
  }
  j["gains_paper_layout"] = {{"kp", paper_layout(out.gains.kp)},
                             {"kd", paper_layout(out.gains.kd)},
                             {"ki", paper_layout(out.gains.ki)}};
  out.summary = j;
  return out;
}

void write_tuning(const std::filesystem::path& dir, const GainTuningResult& r,
                  ControllerKind controller) {
  const std::string history = tune::history_csv(r.tuning.run.history);
  if (r.interrupted()) {  // the history so far, and no summary: not a complete run
    begin_run_outputs(dir);
    write_file_atomic(dir / "history.csv", history);
    return;
  }
  write_run_files(dir, RunKind::Tune,
                  {{"history.csv", history},
                   {"gains.toml", gains_to_toml(r.gains, controller)},
                   {"log.csv", log_csv(r.best.log)}},
                  r.summary);
}

}  // namespace urtrace
