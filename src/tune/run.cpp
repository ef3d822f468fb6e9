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

}  // namespace

RunResult run_optimisation(Problem& problem, Algorithm& algorithm, BatchEvaluator& evaluator,
                           const AlgorithmSettings& settings, const RunOptions& options) {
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
    if (options.checkpoint.has_parent_path()) ensure_directory(options.checkpoint.parent_path());
    write_file_atomic(options.checkpoint, cp.dump());
  };
  auto finish_generation = [&] {
    result.history.push_back(record(algorithm, generation, evaluations(), elapsed()));
    checkpoint();
    if (options.on_generation) options.on_generation(result.history.back());
  };

  if (!restored) {
    algorithm.initialise(problem, evaluator);
    finish_generation();
  }
  while (!algorithm.finished(generation)) {
    // an algorithm that cannot be saved mid-run (pagmo-pso) has done all its work in its first
    // generation: stopping after it would discard the result, so it finishes (for free)
    if (options.stop && options.stop->load() && (algorithm.resumable() || generation == 0)) {
      result.interrupted = true;
      break;
    }
    algorithm.evolve(problem, evaluator);
    ++generation;
    finish_generation();
  }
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
