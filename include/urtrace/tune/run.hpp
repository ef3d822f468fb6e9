#pragma once
// Running an algorithm on a problem generation by generation: the per-generation history, an
// atomic checkpoint after every generation, resuming from it, and stopping on request.

#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "urtrace/tune/algorithm.hpp"

namespace urtrace::tune {

/// One row of history.csv.
struct GenerationRecord {
  int generation = 0;  ///< 0 is the initial population
  long evaluations = 0;
  double best = 0;  ///< best fitness found so far
  double mean = 0;  ///< mean fitness of the current population
  double std = 0;   ///< its standard deviation
  double elapsed_s = 0;
};

/// Ends a run before its budget. None of them changes the run up to where it stops, and none is
/// part of a checkpoint's fingerprint: a stopped run resumes (with other criteria, or none) into
/// exactly the run that was never stopped.
struct StopCriteria {
  std::optional<double> target_fitness;  ///< stop once the best fitness is at or below it
  double max_seconds = 0;  ///< stop after the first generation that ends past this many seconds of
                           ///< this call (a resumed run's clock starts again); 0: no limit
  /// Stop once the best fitness has improved by less than `stall_tolerance` (relative to the
  /// best `stall_generations` generations earlier) over the last `stall_generations`
  /// generations; 0: never.
  int stall_generations = 0;
  double stall_tolerance = 1e-3;
  bool any() const { return target_fitness || max_seconds > 0 || stall_generations > 0; }
  /// Error(BadInput) naming target_fitness, max_seconds, stall_generations or stall_tolerance.
  void validate() const;
};

/// Why a run ended.
enum class StopReason { Budget, Target, Time, Stall, Interrupted };
const char* to_string(StopReason reason);

struct RunOptions {
  std::filesystem::path checkpoint;  ///< written after every generation (empty: none)
  bool resume = false;               ///< continue from `checkpoint`
  /// What the checkpoint must match to be resumed (problem and settings); stored in it.
  nlohmann::json fingerprint;
  std::function<void(const GenerationRecord&)> on_generation;
  const std::atomic<bool>* stop = nullptr;  ///< checked after every checkpoint
  StopCriteria criteria;
};

struct RunResult {
  std::vector<GenerationRecord> history;
  Vector best_x;
  double best_f = 0;
  long evaluations = 0;
  double elapsed_s = 0;
  bool interrupted = false;  ///< stopped on request, with a checkpoint to resume from
  StopReason stop_reason = StopReason::Budget;
  std::string stop_detail;  ///< one line: why it stopped where it did
};

/// Runs `algorithm` until it has done settings.generations generations (or spent its budget),
/// until one of options.criteria holds, or until *options.stop becomes true. The criteria are
/// checked after every generation, the initial population included. With options.resume, the state
/// comes from the checkpoint, which must have been written for the same fingerprint (else
/// Error(BadInput) naming the difference).
RunResult run_optimisation(Problem& problem, Algorithm& algorithm, BatchEvaluator& evaluator,
                           const AlgorithmSettings& settings, const RunOptions& options);

/// history.csv text: generation, evaluations, best, mean, std, elapsed_s.
std::string history_csv(const std::vector<GenerationRecord>& history);

}  // namespace urtrace::tune
