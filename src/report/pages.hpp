#pragma once
// The pages of each kind of run directory (report.cpp picks one by the directory's kind).

#include <filesystem>

#include <nlohmann/json.hpp>

#include "page.hpp"

namespace urtrace::report {

/// A track run's page; with `tuned`, a tune run's (the best gains' rollout, plus the tuning).
Page track_page(const std::filesystem::path& dir, const nlohmann::json& summary, bool tuned);
Page plan_page(const std::filesystem::path& dir, const nlohmann::json& summary);
Page step_page(const std::filesystem::path& dir, const nlohmann::json& summary);
/// An export's page from its summary (`summary_path`, FILE.summary.json beside the exported file).
Page export_page(const std::filesystem::path& summary_path, const nlohmann::json& summary);
/// The study's whole report from study.json (the contract in docs/architecture.md).
Page study_page(const std::filesystem::path& dir, const nlohmann::json& study);

/// summary.json (or another JSON file) of a run; throws Error(BadInput) naming the file.
nlohmann::json read_json(const std::filesystem::path& path);

/// Joint angles q1_rad..q6_rad of every row of a CSV (log.csv, step_*.csv, path.csv).
std::vector<Joints> joint_rows(const struct Csv& csv);

/// The shell quoting of one argument, for the commands printed under each item.
std::string shell_word(const std::string& word);

}  // namespace urtrace::report
