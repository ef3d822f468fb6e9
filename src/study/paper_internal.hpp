#pragma once
// Private to `urtrace paper`: what paper.cpp (the parts and their schedule) hands to
// paper_tables.cpp (the tables, figures, claims and study.json).

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "urtrace/study/paper.hpp"

namespace urtrace::paper {

struct StudyTiming {
  double wall_s = 0;
  long long rollout_steps = 0;  ///< mj_step calls of the rollouts this run made
  double bare_step_s = 0;       ///< one bare mj_step, measured at the start of the run
  double cpu_s = 0;  ///< this process's user + system time over the same span (all threads)
  int cores = 1;
  int parts_run = 0, parts_skipped = 0;
};

/// Writes DIR/tables, DIR/figures and, last, DIR/study.json from the parts' run directories and
/// their records (part.json, in the study's order); returns study.json.
nlohmann::json write_study(const std::filesystem::path& root, const PaperRequest& request,
                           const PaperBudget& budget, const std::vector<nlohmann::json>& parts,
                           const StudyTiming& timing);

/// `text` with the first `from` replaced by `to` (Error(Internal) if absent).
std::string replace_once(std::string text, const std::string& from, const std::string& to);

}  // namespace urtrace::paper
