#pragma once
// The one tuning driver every tuning in urtrace runs through (controller gains, APF intensities):
// the worker threads and their evaluator, the algorithm, checkpoints and resume, the history and
// progress with evaluations per second and time left. It writes nothing but the checkpoint it is
// asked for and prints nothing: progress reaches the caller through a callback.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "urtrace/tune/algorithm.hpp"
#include "urtrace/tune/mpi.hpp"
#include "urtrace/tune/run.hpp"

namespace urtrace::tune {

/// Where a tuning is after a generation.
struct Progress {
  GenerationRecord record;
  int generations = 0;  ///< the run's generations after the initial population
  long budget = 0;      ///< its evaluations in all
  double evaluations_per_s = 0;
  double seconds_left = 0;  ///< at the rate so far
};

/// A tuning's settings shared by every problem; validate() names the setting and the value.
struct TuningRequest {
  AlgorithmSettings settings;
  int threads = 0;                   ///< worker threads; 0: every core
  std::filesystem::path checkpoint;  ///< written after every generation (empty: none)
  bool resume = false;               ///< continue from `checkpoint`
  /// Everything that changes the result besides `settings` (the problem, a hash of the scenario
  /// text): a checkpoint is resumed only for an identical fingerprint.
  nlohmann::json fingerprint;
  std::function<void(const Progress&)> on_progress;
  const std::atomic<bool>* stop = nullptr;  ///< stop after the next checkpoint once true
  StopCriteria criteria;                    ///< end early (not part of the fingerprint)
  /// Spread the evaluations over this MPI world's ranks (`threads` on each): rank 0 runs the
  /// tuning, every other rank serves its evaluations and returns a Tuning with `worker` set.
  const MpiWorld* mpi = nullptr;
  /// Instead of the whole world, this team (a study part's): its leader runs the tuning, any
  /// other rank serves it; ranks may join while it runs (MpiTeam).
  std::optional<MpiTeam> team;
  void validate() const;
};

struct Tuning {
  RunResult run;
  bool worker = false;       ///< an MPI rank other than 0: it served evaluations, holds no result
  int ranks = 1;             ///< MPI ranks that computed (1 without MPI)
  int threads = 0;           ///< worker threads used (over every rank)
  nlohmann::json algorithm;  ///< the algorithm as it describes itself
};

/// Tunes `problem` as `request` says. Refuses (Error(BadInput)) a resume without a checkpoint,
/// and a fresh run where a checkpoint already exists (it would be overwritten).
Tuning run_tuning(Problem& problem, const TuningRequest& request);

/// 64-bit FNV-1a of `text`, as 16 hex digits: the scenario's fingerprint in checkpoints.
std::string text_hash(const std::string& text);

}  // namespace urtrace::tune
