#pragma once
// Private to `urtrace paper`'s writer: the study directory as the tables (tables.cpp) and the
// claims (claims.cpp) read and write it — CSV tables, the parts' summaries and records, the
// entries of study.json — and what the sections hand the claims (Evidence).

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "internal.hpp"
#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/metrics/statistics.hpp"
#include "urtrace/robot/robot_model.hpp"

namespace urtrace::paper {

namespace fs = std::filesystem;
using nlohmann::json;

// ---- CSV in and out -------------------------------------------------------------------------

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int column(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw Error(ErrorKind::Internal, "paper study: no column " + name);
    return int(it - header.begin());
  }
};

inline std::string num(double v) {
  return std::isfinite(v) ? format_double(v) : "";
}

inline std::string csv_text(const Table& t) {
  std::string out;
  for (std::size_t i = 0; i < t.header.size(); ++i) out += (i ? "," : "") + t.header[i];
  out += "\n";
  for (const auto& row : t.rows) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      std::string cell = row[i];
      if (cell.find_first_of(",\"\n") != std::string::npos) {
        std::string q = "\"";
        for (char c : cell) q += c == '"' ? std::string("\"\"") : std::string(1, c);
        cell = q + "\"";
      }
      out += (i ? "," : "") + cell;
    }
    out += "\n";
  }
  return out;
}

// the run directories' CSVs hold numbers only, so a plain split is enough
inline Table read_csv(const fs::path& path, int every = 1) {
  std::istringstream in(read_file(path));
  Table t;
  std::string line;
  std::getline(in, line);
  std::stringstream h(line);
  for (std::string cell; std::getline(h, cell, ',');) t.header.push_back(cell);
  int i = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (i++ % every) continue;
    std::vector<std::string> row;
    std::stringstream r(line);
    for (std::string cell; std::getline(r, cell, ',');) row.push_back(cell);
    if (line.back() == ',') row.emplace_back();  // an empty last cell (a non-finite value)
    t.rows.push_back(row);
  }
  return t;
}

inline double to_double(const std::string& s) {
  return s.empty() ? NAN : std::stod(s);
}

/// The study directory being written: its parts' summaries (read once), records, and the
/// tables' and figures' entries of study.json in the order they are written.
struct Study {
  fs::path root;
  int seeds = 1;
  PaperBudget budget;
  const std::vector<json>* parts = nullptr;
  json tables = json::array(), figures = json::array();
  std::map<std::string, json> summaries;

  const json& summary(const std::string& part) {
    auto it = summaries.find(part);
    if (it == summaries.end())
      it = summaries.emplace(part, json::parse(read_file(root / "parts" / part / "summary.json")))
               .first;
    return it->second;
  }
  const json& record(const std::string& part) const {
    for (const json& p : *parts)
      if (p["name"] == part) return p;
    throw Error(ErrorKind::Internal, "paper study: no part " + part);
  }
  std::string command(const std::string& part) const {
    return record(part)["command"].get<std::string>();
  }
  void table(const std::string& id, const std::string& title, const std::string& caption,
             const std::string& command, const Table& t, json extra = json::object()) {
    write_file_atomic(root / "tables" / (id + ".csv"), csv_text(t));
    json e = {{"id", id},
              {"title", title},
              {"caption", caption},
              {"command", command},
              {"csv", "tables/" + id + ".csv"}};
    e.update(extra);
    tables.push_back(e);
  }
  void figure(const std::string& id, const std::string& title, const std::string& caption,
              const std::string& command, const Table& t, json spec) {
    write_file_atomic(root / "figures" / (id + ".csv"), csv_text(t));
    json e = {{"id", id},
              {"title", title},
              {"caption", caption},
              {"command", command},
              {"csv", "figures/" + id + ".csv"}};
    e.update(spec);
    figures.push_back(e);
  }
};

inline std::string seed_part(const std::string& stem, int seed) {
  return stem + "-s" + std::to_string(seed);
}

inline std::string tune_name(const std::string& contour, const std::string& fitness,
                             const std::string& algorithm, const std::string& controller, int seed,
                             const std::string& suffix = "") {
  return seed_part("tune-" + contour + "-" + fitness + "-" + algorithm + "-" + controller + suffix,
                   seed);
}

inline std::string upper(std::string s) {
  for (char& c : s) c = char(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// median, min and max of the best-so-far of several histories, row by row
inline Table history_band(Study& st, const std::vector<std::string>& parts,
                          const std::string& group, const std::string& group_value,
                          const std::string& column, Table band = {}) {
  if (band.header.empty()) band.header = {group, "generation", "evaluations", "median", "lo", "hi"};
  std::vector<Table> h;
  std::size_t rows = SIZE_MAX;
  for (const std::string& p : parts) {
    h.push_back(read_csv(st.root / "parts" / p / "history.csv"));
    rows = std::min(rows, h.back().rows.size());
  }
  if (h.empty()) return band;
  const int c = h[0].column(column), g = h[0].column("generation"), e = h[0].column("evaluations");
  for (std::size_t r = 0; r < rows; ++r) {
    std::vector<double> v;
    for (const Table& t : h) v.push_back(to_double(t.rows[r][c]));
    band.rows.push_back({group_value, h[0].rows[r][g], h[0].rows[r][e], num(median(v)),
                         num(*std::min_element(v.begin(), v.end())),
                         num(*std::max_element(v.begin(), v.end()))});
  }
  return band;
}

inline json sources_for(const std::vector<std::pair<std::string, std::string>>& pairs) {
  json s = json::object();
  for (const auto& [column, pointer] : pairs) s[column] = pointer;
  return s;
}

/// A joint faster than this over a step's last 0.2 s is still moving (not settled) [rad/s].
constexpr double kResidualSpeedLimit = 0.05;

/// The paper's contours and fitness functions, in the tables' order.
inline const std::vector<std::string> kContours{"linear", "circular"};
inline const std::vector<std::string> kFitnesses{"ise", "iae", "msdae"};

/// One contour and fitness of Tables 4-6 over the seeds.
struct GainCell {
  std::vector<double> best, ec_mean, ec_max, tau_sum, iae;
  std::vector<Joints> tau;
};

/// What the tables and figures found that the claims test.
struct Evidence {
  std::map<std::string, std::map<std::string, GainCell>> cells;  ///< contour → fitness
  Table fig8;  ///< Fig. 8's bars, gathered with Table 6's medians
  double hand_overshoot = 0, tuned_overshoot[2] = {0, 0};  ///< PDC's largest, in %
  double true_overshoot = 0;                 ///< PDC's largest over the true steps, in %
  std::vector<double> target_overshoot;      ///< PDC's largest per further target, in %
  int pdc_step_rows = 0, residual_rows = 0;  ///< PDC step rows, and those still moving
  double residual_max = 0;                   ///< PDC's largest residual speed [rad/s]
  /// per obstacle placement: the three cases' whole-arm clearances, and the mean deviations over
  /// the APF's arc of PDC-APF and the APF alone
  std::vector<double> pdcapf_arc_mean, pdcapf_clearance, apf_arc_mean, apf_clearance,
      ignore_clearance;
  std::map<std::string, std::vector<double>> by_tuner;  ///< best IAE per seed
  std::map<std::string, double> zn_iae, hand_iae;       ///< per contour
  std::vector<double> energy_diff;                      ///< DE minus Table 7, per scene
  bool de_scenes_ok = true;
};

/// The claims tested over the seeds, written as tables/claims.csv: each claim an
/// intersection-union test of its paired tests (its p the largest of theirs), Holm over the
/// claims' p, a difference below `min_effect` of the better arm equivalent; returns study.json's
/// `claims`.
json write_claims(Study& st, Evidence& ev, double alpha, double min_effect);

}  // namespace urtrace::paper
