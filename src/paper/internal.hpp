#pragma once
// Private to `urtrace paper`: the parts (parts.cpp), which the schedule (schedule.cpp) runs and
// whose run directories the tables (tables.cpp) and the claims (claims.cpp) are read from.

#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "urtrace/paper/study.hpp"

namespace urtrace::paper {

/// What a part runs: a gain tuning, a track, a plan, a step response, Ziegler-Nichols.
enum class PartKind { Tune, Track, Plan, Step, Zn };
const char* to_string(PartKind kind);  ///< "tune", "track", "plan", "step", "zn"

/// What a running part is told and tells: stop (checkpoint and return), its fraction done, and
/// whether it stopped before its end.
struct PartRun {
  const std::atomic<bool>* stop = nullptr;
  std::function<void(double)> progress;  ///< the part's own fraction done
  bool interrupted = false;
  /// Under `paper --mpi`, a tuning part's team: this rank leads it (other ranks may join its
  /// batches), or helps the rank that leads it (then the part only serves its evaluations, and
  /// writes nothing).
  std::optional<tune::MpiTeam> team;
  bool helping() const { return team && !team->leading(); }
};

/// One part of the study: its run directory's name, what it depends on, its estimated cost and
/// the command that reproduces it; `run` writes the run directory and returns the part record's
/// `extra` (figures the tables need beyond the run's summary).
struct Part {
  std::string name;
  PartKind kind = PartKind::Track;
  std::vector<std::string> deps;
  double cost = 1;  ///< estimated single-core cost [control steps]
  int batch = 0;    ///< a tuning's evaluations per batch, which other ranks may share (0: none)
  std::string command;
  std::function<nlohmann::json(const std::filesystem::path& dir, const std::filesystem::path& root,
                               PartRun& run)>
      run;
};

/// Every part of a study of `seeds` seeds at budgets `b`, in the study's order.
std::vector<Part> study_parts(int seeds, const PaperBudget& b);

/// The study's time over every run into its directory (a resumed study sums its runs).
struct StudyTiming {
  double wall_s = 0;
  double floor_s = 0;           ///< Σ over the runs of rollout_steps × bare_step_s ÷ cores
  long long rollout_steps = 0;  ///< mj_step calls of the rollouts the runs made
  double bare_step_s = 0;       ///< one bare mj_step, this run's median probe
  double bare_step_min_s = 0, bare_step_max_s = 0;  ///< this run's fastest and slowest probe
  int bare_step_probes = 0;
  double bare_step_alone_s = 0;  ///< this run's 5 probes at the start, before any part runs
  double bare_cpu_s = 0;         ///< Σ over the runs of rollout_steps × their bare_step_s
  double cpu_s = 0;              ///< the runs' user + system time (all threads)
  double core_seconds = 0;       ///< Σ over the runs of wall_s × cores
  double this_run_wall_s = 0;
  int runs = 1;
  int cores = 1;
  int parts_run = 0, parts_skipped = 0;  ///< in this run
};

/// Writes DIR/tables, DIR/figures and, last, DIR/study.json from the parts' run directories and
/// their records (part.json, in the study's order); returns study.json.
nlohmann::json write_study(const std::filesystem::path& root, const PaperRequest& request,
                           const PaperBudget& budget, const std::vector<nlohmann::json>& parts,
                           const StudyTiming& timing);

/// The sphere's angles on the circle [deg] of the obstacle claims' placements (Figs. 14-15's three
/// cases each), the paper's scene (90) first; a study uses the first budget.obstacle_placements.
extern const std::vector<int> kPlacementsDeg;
/// The parts' name suffix of placement `deg`: "" for the paper's scene, else "-at<deg>".
std::string placement_suffix(int deg);

/// `text` with the first `from` replaced by `to` (Error(Internal) if absent).
std::string replace_once(std::string text, const std::string& from, const std::string& to);

}  // namespace urtrace::paper
