#include "urtrace/tune/run.hpp"

#include <chrono>
#include <cmath>

#include "checkpoint.hpp"
#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"

namespace urtrace::tune {
namespace {

constexpr const char* kFormat = "urtrace-checkpoint-1";

// value() of a non-string "format" would throw: compare as JSON
nlohmann::json json_string() {
  return "";
}

GenerationRecord record(const Algorithm& a, int generation, long evaluations, double elapsed) {
  GenerationRecord r;
  r.generation = generation;
  r.evaluations = evaluations;
  r.best = a.best_f();
  const auto& f = a.fitness();
  double sum = 0, sq = 0;
  for (double v : f) sum += v;
  r.mean = sum / double(f.size());
  for (double v : f) sq += (v - r.mean) * (v - r.mean);
  r.std = std::sqrt(sq / double(f.size()));
  r.elapsed_s = elapsed;
  return r;
}

nlohmann::json to_json(const GenerationRecord& r) {
  return {{"generation", r.generation},
          {"evaluations", r.evaluations},
          {"best", r.best},
          {"mean", r.mean},
          {"std", r.std},
          {"elapsed_s", r.elapsed_s}};
}

GenerationRecord from_json(const nlohmann::json& j) {
  GenerationRecord r;
  r.generation = j.at("generation").get<int>();
  r.evaluations = j.at("evaluations").get<long>();
  r.best = j.at("best").get<double>();
  r.mean = j.at("mean").get<double>();
  r.std = j.at("std").get<double>();
  r.elapsed_s = j.at("elapsed_s").get<double>();
  return r;
}

// the first key whose values differ, as a dotted path, for the resume error
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b,
                             const std::string& prefix = "") {
  for (auto it = a.begin(); it != a.end(); ++it) {
    const std::string key = prefix + it.key();
    if (!b.contains(it.key())) return "'" + key + "' is missing";
    const nlohmann::json& other = b.at(it.key());
    if (other == it.value()) continue;
    if (it.value().is_object() && other.is_object())
      return first_difference(it.value(), other, key + ".");
    return "'" + key + "' was " + it.value().dump() + ", now " + other.dump();
  }
  for (auto it = b.begin(); it != b.end(); ++it)
    if (!a.contains(it.key())) return "'" + prefix + it.key() + "' is new";
  return "";
}

std::string num(double v) {
  return format_number(v, 6);
}

}  // namespace

void StopCriteria::validate() const {
  if (target_fitness && !std::isfinite(*target_fitness))
    throw_bad_setting("target_fitness",
                      "target_fitness must be a finite number, got " + num(*target_fitness));
  if (!(max_seconds >= 0) || !std::isfinite(max_seconds))
    throw_bad_setting("max_seconds",
                      "max_seconds must be a finite number of seconds >= 0 (0: no "
                      "limit), got " +
                          num(max_seconds));
  if (stall_generations < 0)
    throw_bad_setting("stall_generations", "stall_generations must be at least 0 (0: never), got " +
                                               std::to_string(stall_generations));
  if (!(stall_tolerance >= 0 && stall_tolerance < 1))
    throw_bad_setting("stall_tolerance",
                      "stall_tolerance must lie in [0, 1), got " + num(stall_tolerance));
}

const char* to_string(StopReason r) {
  switch (r) {
    case StopReason::Budget:
      return "budget";
    case StopReason::Target:
      return "target_fitness";
    case StopReason::Time:
      return "max_seconds";
    case StopReason::Stall:
      return "stall";
    case StopReason::Interrupted:
      return "interrupted";
  }
  return "budget";
}

RunResult run_optimisation(Problem& problem, Algorithm& algorithm, BatchEvaluator& evaluator,
                           const AlgorithmSettings& settings, const RunOptions& options) {
  options.criteria.validate();
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  double elapsed_before = 0;
  long evaluations_before = 0;
  RunResult result;
  const nlohmann::json fingerprint = {{"settings",
                                       {{"algorithm", settings.algorithm},
                                        {"np", settings.np},
                                        {"generations", settings.generations},
                                        {"cr", settings.cr},
                                        {"f", settings.f},
                                        {"seed", settings.seed}}},
                                      {"problem", options.fingerprint}};

  int generation = 0;
  if (options.resume) {
    if (options.checkpoint.empty() || !std::filesystem::exists(options.checkpoint))
      throw_bad_input("--resume: no checkpoint at '" + options.checkpoint.string() + "'");
    nlohmann::json cp;
    try {
      cp = nlohmann::json::parse(read_file(options.checkpoint));
    } catch (const nlohmann::json::exception& e) {
      throw_bad_input("--resume: '" + options.checkpoint.string() +
                      "' is not a checkpoint: " + e.what());
    }
    if (!cp.is_object() || cp.value("format", json_string()) != kFormat)
      throw_bad_input("--resume: '" + options.checkpoint.string() +
                      "' is not a urtrace checkpoint");
    validate_checkpoint_header(cp, options.checkpoint);
    const std::string diff =
        first_difference(cp.at("fingerprint").at("settings"), fingerprint.at("settings"));
    const std::string pdiff =
        first_difference(cp.at("fingerprint").at("problem"), fingerprint.at("problem"));
    if (!diff.empty() || !pdiff.empty())
      throw_bad_input("--resume: the checkpoint '" + options.checkpoint.string() +
                      "' was written for another run: " + (diff.empty() ? pdiff : diff));
    if (algorithm.resumable()) {
      validate_checkpoint(cp, settings, problem, options.checkpoint);
      algorithm.restore(cp.at("algorithm"));
      for (const auto& r : cp.at("history")) result.history.push_back(from_json(r));
      generation = result.history.back().generation;
      evaluations_before = cp.at("evaluations").get<long>();
      elapsed_before = cp.at("elapsed_s").get<double>();
    }
  }
  const bool restored = options.resume && algorithm.resumable();

  const auto since_start = [&] {
    return std::chrono::duration<double>(Clock::now() - start).count();
  };
  auto elapsed = [&] {
    return elapsed_before + std::chrono::duration<double>(Clock::now() - start).count();
  };
  auto evaluations = [&] { return evaluations_before + evaluator.evaluations(); };
  auto checkpoint = [&] {
    if (options.checkpoint.empty()) return;
    nlohmann::json cp = {{"format", kFormat},
                         {"fingerprint", fingerprint},
                         {"evaluations", evaluations()},
                         {"elapsed_s", elapsed()},
                         {"algorithm", algorithm.save()}};
    nlohmann::json h = nlohmann::json::array();
    for (const auto& r : result.history) h.push_back(to_json(r));
    cp["history"] = h;
    cp["digest_fnv1a64"] = checkpoint_digest(cp);
    if (options.checkpoint.has_parent_path()) ensure_directory(options.checkpoint.parent_path());
    write_file_atomic(options.checkpoint, cp.dump());
  };
  auto finish_generation = [&] {
    // a generation only replayed (pagmo-pso) is recorded where it really ended
    if (const auto end = algorithm.replayed_generation_end())
      result.history.push_back(
          record(algorithm, generation, evaluations_before + end->evaluations,
                 elapsed_before + std::chrono::duration<double>(end->at - start).count()));
    else
      result.history.push_back(record(algorithm, generation, evaluations(), elapsed()));
    checkpoint();
    if (options.on_generation) options.on_generation(result.history.back());
  };

  // a criterion that holds after the latest generation, with its one-line reason
  const StopCriteria& c = options.criteria;
  auto criterion_met = [&]() -> bool {
    const GenerationRecord& last = result.history.back();
    if (c.target_fitness && last.best <= *c.target_fitness) {
      result.stop_reason = StopReason::Target;
      result.stop_detail = "the best fitness " + num(last.best) + " reached the target " +
                           num(*c.target_fitness) + " at generation " +
                           std::to_string(last.generation);
      return true;
    }
    if (c.stall_generations > 0 && result.history.size() > std::size_t(c.stall_generations)) {
      // one row per generation, so this one is stall_generations generations earlier
      const GenerationRecord& then =
          result.history[result.history.size() - 1 - std::size_t(c.stall_generations)];
      const double gain = (then.best - last.best) / std::max(std::abs(then.best), 1e-300);
      if (gain < c.stall_tolerance) {
        result.stop_reason = StopReason::Stall;
        result.stop_detail = "the best fitness improved by " + num(gain * 100) + " % over " +
                             std::to_string(c.stall_generations) + " generations (to generation " +
                             std::to_string(last.generation) + "), less than the stall tolerance " +
                             num(c.stall_tolerance * 100) + " %";
        return true;
      }
    }
    if (c.max_seconds > 0 && since_start() >= c.max_seconds) {
      result.stop_reason = StopReason::Time;
      result.stop_detail = "max_seconds " + num(c.max_seconds) + " s passed at generation " +
                           std::to_string(last.generation);
      return true;
    }
    return false;
  };

  if (!restored) {
    algorithm.initialise(problem, evaluator);
    finish_generation();
  }
  while (!algorithm.finished(generation)) {
    if (algorithm.stoppable() && criterion_met()) break;
    // an algorithm that cannot be saved mid-run (pagmo-pso) has done all its work in its first
    // generation: stopping after it would discard the result, so it finishes (for free)
    if (options.stop && options.stop->load() && (algorithm.resumable() || generation == 0)) {
      result.interrupted = true;
      result.stop_reason = StopReason::Interrupted;
      result.stop_detail = "interrupted after generation " + std::to_string(generation);
      break;
    }
    algorithm.evolve(problem, evaluator);
    ++generation;
    finish_generation();
  }
  if (result.stop_reason == StopReason::Budget)
    result.stop_detail = "the budget of " + std::to_string(settings.budget()) +
                         " evaluations is spent" +
                         (c.any() && !algorithm.stoppable()
                              ? " (" + settings.algorithm +
                                    " runs every generation in one call: the stopping criteria "
                                    "were not checked)"
                              : std::string());
  result.best_x = algorithm.best_x();
  result.best_f = algorithm.best_f();
  result.evaluations = evaluations();
  result.elapsed_s = elapsed();
  return result;
}

std::string history_csv(const std::vector<GenerationRecord>& history) {
  std::string out = "generation,evaluations,best,mean,std,elapsed_s\n";
  for (const auto& r : history)
    out += std::to_string(r.generation) + "," + std::to_string(r.evaluations) + "," +
           format_double(r.best) + "," + format_double(r.mean) + "," + format_double(r.std) + "," +
           format_double(r.elapsed_s) + "\n";
  return out;
}

}  // namespace urtrace::tune
