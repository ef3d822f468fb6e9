#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.hpp"
#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/io/run_directory.hpp"
#include "urtrace/scenario/tuning.hpp"
#include "urtrace/tune/mpi.hpp"

namespace urtrace::cli {
namespace {

struct TuneOptions {
  std::string scenario, fitness, algorithm, bounds, params, controller, out;
  int np = 0, generations = 0, threads = 0, stall_generations = 0;
  double cr = 0, f = 0, target_fitness = 0, max_seconds = 0, stall_tolerance = 1e-3;
  long long seed = 0;
  bool resume = false, include_scenario_gains = false, mpi = false;
  std::string robust;
  int ensemble = 8, holdout = 16;
  long long ensemble_seed = 1, holdout_seed = -1;
  // which of the scenario's [tune] values the command line overrides
  CLI::Option *np_opt = nullptr, *generations_opt = nullptr, *cr_opt = nullptr, *f_opt = nullptr,
              *seed_opt = nullptr, *target_opt = nullptr;
};

void tune_command(const TuneOptions& options, const tune::MpiWorld* world);

}  // namespace

void add_tune_commands(CLI::App& app) {
  auto o = std::make_shared<TuneOptions>();
  CLI::App* t = app.add_subcommand(
      "tune", "Tune the controller gains by differential evolution (or another optimiser)");
  t->add_option("scenario", o->scenario, "built-in name or TOML file")->required();
  t->add_option("--fitness", o->fitness, "iae, ise or msdae (default: the scenario's [tune])");
  t->add_option("--algorithm", o->algorithm,
                "lshade (recommended: the default where the scenario names none), de (the "
                "paper's), de-best, shade, pagmo-sade, pagmo-pso, pagmo-sga, pagmo-cmaes");
  o->np_opt = t->add_option("--np", o->np,
                            "population size (default: the scenario's, else 18 for lshade, 30 "
                            "for the others: the paper's)");
  o->generations_opt = t->add_option(
      "--generations", o->generations,
      "generations after the first (default: the scenario's, else 84 for lshade, 50 for the "
      "others: the paper's)");
  o->cr_opt = t->add_option("--cr", o->cr, "crossover probability of de, de-best (paper: 0.9)");
  o->f_opt = t->add_option("--f", o->f, "scale factor of de, de-best (paper: 0.5)");
  o->seed_opt = t->add_option("--seed", o->seed, "random seed (a whole number >= 0)");
  t->add_option("--bounds", o->bounds, "lo,hi for every tuned gain (paper: 0,10000)");
  t->add_option("--params", o->params,
                "gains to tune for every joint, e.g. kp,kd (default kp,kd,ki)");
  t->add_option("--controller", o->controller,
                controller_kind_names(" or ") + " (default: the scenario's)");
  t->add_option("--threads", o->threads, "worker threads (default: every core)");
  o->target_opt = t->add_option("--target-fitness", o->target_fitness,
                                "stop once the best fitness is at or below this value");
  t->add_option("--max-seconds", o->max_seconds,
                "stop after the first generation that ends past this many seconds");
  t->add_option("--stall-generations", o->stall_generations,
                "stop once the best improved by less than --stall-tolerance over this many "
                "generations (default 0: never)");
  t->add_option("--stall-tolerance", o->stall_tolerance,
                "relative improvement that counts as progress (default 1e-3)");
  t->add_flag("--include-scenario-gains", o->include_scenario_gains,
              "put the scenario's own gains into the initial population");
  t->add_option("--robust", o->robust,
                "mean, p95 or worst: tune every candidate on --ensemble plants drawn from the "
                "scenario's [uncertainty], its fitness their mean, 95th percentile or worst");
  t->add_option("--ensemble", o->ensemble, "plants of a robust tuning")->capture_default_str();
  t->add_option("--ensemble-seed", o->ensemble_seed, "their draws")->capture_default_str();
  t->add_option("--holdout", o->holdout, "held-out plants the tuned gains are checked on")
      ->capture_default_str();
  t->add_option("--holdout-seed", o->holdout_seed, "their draws (default: --ensemble-seed + 1000)");
  t->add_flag("--resume", o->resume, "continue the run whose checkpoint is in --out");
  t->add_flag("--mpi", o->mpi,
              "spread the evaluations over the MPI ranks this runs on (mpirun, srun): rank 0 "
              "tunes and writes, every rank uses --threads");
  t->add_option("--out", o->out, "directory for gains.toml, history.csv, summary.json, ...")
      ->required();
  t->callback(
      [o] { with_mpi(o->mpi, [&](const tune::MpiWorld* world) { tune_command(*o, world); }); });
}

namespace {

void tune_command(const TuneOptions& options, const tune::MpiWorld* world) {
  const auto o = &options;
  const bool worker = world && world->rank() != 0;
  {
    const Scenario s = load_scenario(o->scenario);
    if (!o->algorithm.empty()) naming_flags([&] { return tune::parse_algorithm(o->algorithm); });
    std::optional<ControllerKind> controller;
    if (!o->controller.empty())
      controller = naming_flags([&] { return parse_controller_kind(o->controller); });
    GainTuningRequest r = gain_tuning_request(s, o->algorithm, controller);
    tune::AlgorithmSettings& a = r.tuning.settings;
    if (o->np_opt->count()) a.np = o->np;
    if (o->generations_opt->count()) a.generations = o->generations;
    if (o->cr_opt->count()) a.cr = o->cr;
    if (o->f_opt->count()) a.f = o->f;
    if (o->seed < 0) throw_bad_input("--seed must not be negative, got " + std::to_string(o->seed));
    if (o->seed_opt->count()) a.seed = std::uint64_t(o->seed);
    if (!o->fitness.empty()) r.fitness = naming_flags([&] { return parse_fitness(o->fitness); });
    if (!o->bounds.empty()) {
      const auto b = parse_number_list("--bounds", o->bounds, 2);
      r.space.bounds = uniform_gain_bounds(b[0], b[1]);
    }
    if (!o->params.empty()) {
      r.space.params.clear();
      std::size_t start = 0;
      while (start <= o->params.size()) {
        const std::size_t comma = o->params.find(',', start);
        const std::string name = o->params.substr(start, comma - start);
        r.space.params.push_back(naming_flags([&] { return parse_gain(name); }));
        if (comma == std::string::npos) break;
        start = comma + 1;
      }
    }
    if (o->threads < 0)
      throw_bad_input("--threads must be at least 1, got " + std::to_string(o->threads));
    r.tuning.threads = o->threads;
    if (o->target_opt->count()) r.tuning.criteria.target_fitness = o->target_fitness;
    r.tuning.criteria.max_seconds = o->max_seconds;
    r.tuning.criteria.stall_generations = o->stall_generations;
    r.tuning.criteria.stall_tolerance = o->stall_tolerance;
    r.space.include_base = o->include_scenario_gains;
    if (!o->robust.empty()) {
      if (o->ensemble_seed < 0 || o->holdout_seed < -1)
        throw_bad_input("--ensemble-seed and --holdout-seed must not be negative");
      std::optional<std::uint64_t> holdout_seed;
      if (o->holdout_seed >= 0) holdout_seed = std::uint64_t(o->holdout_seed);
      r.robust = naming_flags([&] {
        return robust_tuning(o->robust, o->ensemble, std::uint64_t(o->ensemble_seed), o->holdout,
                             holdout_seed);
      });
    }
    r.tuning.resume = o->resume;
    r.tuning.checkpoint = std::filesystem::path(o->out) / "checkpoint.json";
    r.tuning.on_progress = [](const tune::Progress& p) { print_progress("tune", p); };
    r.tuning.mpi = world;
    if (worker) {
      // serve rank 0's evaluations until it stops
      naming_flags([&] { return tune_gains(s, r); });
      return;
    }

    if (!o->np_opt->count() && !o->generations_opt->count()) {
      const std::string note = s.tune.sizing_note(a.algorithm);
      if (!note.empty()) print_note("tune", note);
    }
    RunDirectory dir(o->out, "tune");
    const GainTuningResult out = [&] {
      const SigintFlag sigint;
      r.tuning.stop = sigint.flag();
      return naming_flags([&] { return tune_gains(s, r); });
    }();
    write_tuning(o->out, out, r.controller);
    dir.commit();
    if (out.interrupted()) {
      throw Error(ErrorKind::Interrupted,
                  "interrupted after generation " +
                      std::to_string(out.tuning.run.history.back().generation) +
                      "; the checkpoint is in " + o->out + ": continue with --resume");
    }
    const tune::RunResult& run = out.tuning.run;
    if (run.stop_reason != tune::StopReason::Budget)
      print_note("tune", "stopped: " + run.stop_detail);
    if (!out.warning.empty()) print_note("tune", "warning: " + out.warning);
    std::printf("%s %s tuned by %s: best %s %.6g (hand gains %.6g), ec_max %.3g um -> %s\n",
                printable(s.name).c_str(), to_string(r.controller), a.algorithm.c_str(),
                to_string(r.fitness), out.tuning.run.best_f, out.hand_fitness.value_or(NAN),
                out.best.result.metrics.ec_max_m * 1e6, printable(o->out).c_str());
  }
}

}  // namespace

}  // namespace urtrace::cli
