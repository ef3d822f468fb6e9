#pragma once
// Checks of a finished study directory shared by the library and CLI tests of `urtrace paper`:
// every table cell that names its source equals that part's summary.json (or part.json), every
// file study.json names exists, the claims have one of the four verdicts.

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "urtrace/metrics/statistics.hpp"

namespace urtrace::testing {

/// Output of a shell command line (stdout and stderr together).
inline std::string shell_output(const std::string& command) {
  std::string out;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return out;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  ::pclose(p);
  return out;
}

inline std::vector<std::vector<std::string>> read_csv_cells(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> row;
    std::string cell;
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cell += '"', ++i;
      } else if (c == '"') {
        quoted = !quoted;
      } else if (c == ',' && !quoted) {
        row.push_back(cell), cell.clear();
      } else {
        cell += c;
      }
    }
    row.push_back(cell);
    rows.push_back(row);
  }
  return rows;
}

inline std::string file_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Every sourced cell of every table equals its part's value; returns the number of cells checked.
inline int check_tables_against_parts(const std::filesystem::path& dir) {
  const nlohmann::json study = nlohmann::json::parse(std::ifstream(dir / "study.json"));
  int checked = 0;
  for (const auto& t : study["tables"]) {
    const auto rows = read_csv_cells(dir / t["csv"].get<std::string>());
    EXPECT_FALSE(rows.empty()) << t["id"];
    if (!t.contains("sources")) continue;
    const auto& header = rows.front();
    const auto column = [&](const std::string& name) {
      const auto it = std::find(header.begin(), header.end(), name);
      EXPECT_NE(it, header.end()) << t["id"] << " has no column " << name;
      return std::size_t(it - header.begin());
    };
    const std::size_t part_col = column(t["part_column"].get<std::string>());
    for (std::size_t r = 1; r < rows.size(); ++r) {
      const std::string part = rows[r][part_col];
      if (part.empty()) continue;  // a row of the paper's own figures
      for (const auto& [name, pointer_json] : t["sources"].items()) {
        std::string pointer = pointer_json.get<std::string>();
        // "{column}": the row's cell of that column ("/gains/{gain}/0")
        for (std::size_t open = pointer.find('{'); open != std::string::npos;
             open = pointer.find('{')) {
          const std::size_t close = pointer.find('}', open);
          pointer.replace(open, close - open + 1,
                          rows[r][column(pointer.substr(open + 1, close - open - 1))]);
        }
        std::filesystem::path file = dir / "parts" / part / "summary.json";
        if (pointer.rfind("part.json:", 0) == 0)
          file = dir / "parts" / part / "part.json", pointer = pointer.substr(10);
        const nlohmann::json source = nlohmann::json::parse(std::ifstream(file));
        const nlohmann::json& v = source.at(nlohmann::json::json_pointer(pointer));
        const std::string& cell = rows[r][column(name)];
        if (v.is_string())
          EXPECT_EQ(cell, v.get<std::string>()) << t["id"] << " row " << r << " " << name;
        else
          EXPECT_EQ(std::stod(cell), v.get<double>()) << t["id"] << " row " << r << " " << name;
        ++checked;
      }
    }
  }
  // the paper's figures in the paper's order (fig3, fig4, ..., fig15), and the potential on a log
  // scale (Fig. 13: a linear scale is one colour but the obstacle's peak)
  int last_number = 0;
  for (const auto& f : study["figures"]) {
    EXPECT_TRUE(std::filesystem::exists(dir / f["csv"].get<std::string>())) << f["id"];
    const std::string id = f["id"];
    if (id.size() > 3 && id.rfind("fig", 0) == 0 &&
        std::isdigit(static_cast<unsigned char>(id[3]))) {
      // a figure's own panels ("fig6_error") follow it; the figures themselves ascend
      const int number = std::stoi(id.substr(3));
      const bool panel = id.find_first_not_of("0123456789", 3) != std::string::npos;
      if (panel)
        EXPECT_EQ(number, last_number) << id << " not right after fig" << number;
      else
        EXPECT_GT(number, last_number) << id << " after fig" << last_number;
      last_number = number;
    }
    if (id == "fig13") {
      EXPECT_TRUE(f.value("log_z", false)) << "Fig. 13 on a linear scale";
    }
  }
  for (const auto& p : study["parts"])
    EXPECT_TRUE(std::filesystem::exists(dir / p["dir"].get<std::string>() / "part.json"))
        << p["name"];
  // Tables 4-5's at_bound, recomputed from each row's part: the joints of the row's gain within
  // 5 % of the box's width of a bound, as the part's summary records gains and box; the paper's
  // rows (no part) carry its printed diag{...}
  for (const char* id : {"table4", "table5"}) {
    const auto rows = read_csv_cells(dir / "tables" / (std::string(id) + ".csv"));
    const auto& head = rows.at(0);
    const auto col = [&](const char* name) {
      const auto it = std::find(head.begin(), head.end(), name);
      EXPECT_NE(it, head.end()) << id << " has no column " << name;
      return std::size_t(it - head.begin());
    };
    int paper_rows = 0;
    for (std::size_t r = 1; r < rows.size(); ++r) {
      if (rows[r].at(col("part")).empty()) {
        EXPECT_EQ(rows[r].at(col("source")), "paper") << id << " row " << r;
        EXPECT_EQ(std::count(rows[r].at(col("paper_diag")).begin(),
                             rows[r].at(col("paper_diag")).end(), ','),
                  2)
            << id << " row " << r << ": the paper prints three entries";
        ++paper_rows;
        continue;
      }
      const nlohmann::json s = nlohmann::json::parse(
          file_text(dir / "parts" / rows[r].at(col("part")) / "summary.json"));
      const std::string g = rows[r].at(col("gain"));
      std::string joined;
      for (int j = 0; j < 6; ++j) {
        const double v = s["gains"][g][j], lo = s["tuning"]["bounds"]["lower"][g][j],
                     hi = s["tuning"]["bounds"]["upper"][g][j];
        const char* side = hi - v <= 0.05 * (hi - lo)   ? "upper"
                           : v - lo <= 0.05 * (hi - lo) ? "lower"
                                                        : nullptr;
        if (side) joined += (joined.empty() ? "" : ", ") + std::to_string(j + 1) + " " + side;
      }
      EXPECT_EQ(rows[r].at(col("at_bound")), joined) << id << " row " << r;
      ++checked;
    }
    EXPECT_EQ(paper_rows, 9) << id << ": three gains of three fitnesses";
  }
  // Holm over the claims' p, recomputed here from study.json's own p column: a claim's p_holm is
  // the step-down adjusted p of its p among the claims with tests, and null for the others
  std::vector<double> ps;
  for (const auto& c : study["claims"])
    if (c["p"].is_number()) ps.push_back(c["p"].get<double>());
  const std::vector<double> adjusted = holm(ps);
  std::size_t k = 0;
  for (const auto& c : study["claims"]) {
    const std::string v = c["verdict"];
    EXPECT_TRUE(v == "holds" || v == "does not hold" || v == "partly" || v == "equivalent" ||
                v == "undetermined")
        << c["id"] << ": " << v;
    if (c["p"].is_number()) {
      EXPECT_NEAR(c["p_holm"].get<double>(), adjusted[k++], 1e-12) << c["id"];
      // the arms of a seed share its draws: every tested claim is tested paired
      EXPECT_EQ(c["test"].get<std::string>().rfind("Wilcoxon signed-rank", 0), 0u) << c["id"];
      ++checked;
    } else {
      EXPECT_TRUE(c["p_holm"].is_null()) << c["id"];
    }
  }
  return checked;
}

/// The rows of a study CSV as maps from column to cell.
inline std::vector<std::map<std::string, std::string>> csv_records(
    const std::filesystem::path& path) {
  const auto rows = read_csv_cells(path);
  std::vector<std::map<std::string, std::string>> out;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    if (rows[r].size() == 1 && rows[r][0].empty()) continue;
    std::map<std::string, std::string> m;
    for (std::size_t c = 0; c < rows[0].size() && c < rows[r].size(); ++c)
      m[rows[0][c]] = rows[r][c];
    out.push_back(m);
  }
  return out;
}

/// The figures' data against what they are drawn from, recomputed here: the paper's printed
/// values (transcribed from its §3 for this test, apart from the study's own copy), Fig. 8's
/// medians from the parts' summaries, Figs. 9-10's tracking errors from the step logs, Figs. 6-7's
/// arc length against the contours' lengths, and the claims' spread figures against the table of
/// Figs. 14-15's cases. Returns the number of values checked.
inline int check_figures_against_parts(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  const nlohmann::json study = nlohmann::json::parse(file_text(dir / "study.json"));
  const int seeds = study["settings"]["seeds"];
  int checked = 0;
  // the paper's Table 6 (e_c, T_m1..T_m6), read off its page; the circle's ISE e_c is printed
  // 2.32x10^6 and read as 10^-6
  const std::map<std::string, std::vector<double>> table6{
      {"linear ISE", {3.72e-6, 0.94, 0.73, 0.63, 0.7, 0.9, 0.56}},
      {"linear IAE", {8.18e-6, 0.56, 0.78, 0.78, 0.7, 0.5, 0.7}},
      {"linear MSDAE", {4.87e-6, 9.46, 0.73, 0.6, 0.67, 0.8, 0.5}},
      {"circular ISE", {2.32e-6, 5.56, 1.43, 0.79, 1.3, 5.4, 0.7}},
      {"circular IAE", {3.23e-6, 5.53, 1.74, 1.33, 1.6, 4.5, 0.9}},
      {"circular MSDAE", {1.29e-6, 5.43, 1.30, 0.84, 1.0, 0.37, 1.6}}};
  for (const auto& r : csv_records(dir / "tables" / "table6.csv")) {
    if (r.at("source") != "paper") continue;
    const auto& v = table6.at(r.at("contour") + " " + r.at("fitness"));
    EXPECT_DOUBLE_EQ(std::stod(r.at("ec_paper_m")), v[0]) << r.at("contour") << r.at("fitness");
    for (int j = 1; j <= 6; ++j)
      EXPECT_DOUBLE_EQ(std::stod(r.at("tau_mean_abs_Nm_j" + std::to_string(j))), v[j]);
    checked += 7;
  }
  // two of Tables 4-5's printed diagonals
  for (const auto& [table, fitness, gain, diag] :
       std::vector<std::tuple<std::string, std::string, std::string, std::string>>{
           {"table4", "IAE", "kp", "9766, 5676, 89"}, {"table5", "MSDAE", "ki", "1202, 127, 90"}}) {
    int found = 0;
    for (const auto& r : csv_records(dir / "tables" / (table + ".csv")))
      if (r.at("source") == "paper" && r.at("fitness") == fitness && r.at("gain") == gain) {
        EXPECT_EQ(r.at("paper_diag"), diag) << table;
        ++found;
      }
    EXPECT_EQ(found, 1) << table << " " << fitness << " " << gain;
    ++checked;
  }
  // Fig. 8: urtrace's bars the median over the seeds of each part's mean |tau|, the paper's
  // Table 6's
  for (const auto& r : csv_records(dir / "figures" / "fig8.csv")) {
    const std::string c = r.at("case"), contour = r.at("contour");
    const int j = std::stoi(r.at("joint"));
    const double v = std::stod(r.at("tau_mean_abs_Nm"));
    const std::string f = c.substr(0, c.find(' '));
    if (c.find("paper") != std::string::npos) {
      EXPECT_DOUBLE_EQ(v, table6.at(contour + " " + f)[std::size_t(j)]) << c;
    } else {
      std::string lower = f;
      for (char& ch : lower) ch = char(std::tolower(static_cast<unsigned char>(ch)));
      std::vector<double> tau;
      for (int seed = 1; seed <= seeds; ++seed)
        tau.push_back(nlohmann::json::parse(file_text(
            dir / "parts" / ("tune-" + contour + "-" + lower + "-de-pdc-s" + std::to_string(seed)) /
            "summary.json"))["metrics"]["tau_mean_abs_Nm"][j - 1]);
      EXPECT_DOUBLE_EQ(v, median(tau)) << contour << " " << c << " joint " << j;
    }
    ++checked;
  }
  // Figs. 6-7 magnified: the arc length at the end is the contour's length (the line's 0.276 m,
  // the circle's 2 pi 0.4 m), every case
  for (const auto& [id, length] : std::vector<std::pair<std::string, double>>{
           {"fig6_error", 0.276}, {"fig7_error", 2 * 3.14159265358979 * 0.4}}) {
    std::map<std::string, double> last;
    for (const auto& r : csv_records(dir / "figures" / (id + ".csv")))
      last[r.at("case")] = std::stod(r.at("s_m"));
    EXPECT_EQ(last.size(), 3u) << id;
    for (const auto& [c, s_end] : last) EXPECT_NEAR(s_end, length, 1e-3 * length) << id << " " << c;
    checked += int(last.size());
  }
  // Figs. 9-10: the reference minus the joint at every sampled row of the step logs
  for (int joint : {2, 3}) {
    const auto fig = csv_records(dir / "figures" / (joint == 2 ? "fig9.csv" : "fig10.csv"));
    std::size_t at = 0;
    for (const char* shape : {"", "-true"})
      for (int config : {1, 2})
        for (const char* c : {"pdc", "tdc"}) {
          const auto log = csv_records(dir / "parts" / ("step-c" + std::to_string(config) + shape) /
                                       ("step_" + std::string(c) + ".csv"));
          for (std::size_t i = 0; i < log.size(); i += 5, ++at) {
            if (at >= fig.size()) {
              ADD_FAILURE() << "fig of joint " << joint << " has fewer rows than its logs";
              return checked;
            }
            const double e = std::stod(log[i].at("qd" + std::to_string(joint) + "_rad")) -
                             std::stod(log[i].at("q" + std::to_string(joint) + "_rad"));
            EXPECT_NEAR(std::stod(fig[at].at("error_rad")), e, 1e-15 + 1e-12 * std::abs(e));
            ++checked;
          }
        }
    EXPECT_EQ(at, fig.size()) << "fig of joint " << joint;
  }
  // the spread of c9 and c10: each placement's values as the cases table has them
  const auto cases = csv_records(dir / "tables" / "fig14_15_cases.csv");
  const auto column_of = [&](const std::string& prefix, const std::string& column) {
    std::vector<double> v;
    for (const auto& r : cases)
      if (r.at("case").rfind(prefix, 0) == 0) v.push_back(std::stod(r.at(column)));
    return v;
  };
  for (const auto& [id, test, arm, prefix, column] :
       std::vector<std::tuple<std::string, std::string, std::string, std::string, std::string>>{
           {"spread_c9", "PDC-APF closer than the APF alone", "PDC-APF", "PDC-APF",
            "arc_deviation_mean_m"},
           {"spread_c9", "PDC-APF closer than the APF alone", "APF alone", "APF alone",
            "arc_deviation_mean_m"},
           {"spread_c10", "APF nearer than PDC-PID", "PDC-PID", "PDC-PID", "min_clearance_m"},
           {"spread_c10", "PDC-APF nearer than the APF", "PDC-APF", "PDC-APF",
            "min_clearance_m"}}) {
    std::vector<double> shown;
    for (const auto& r : csv_records(dir / "figures" / (id + ".csv")))
      if (r.at("test") == test && r.at("arm") == arm) shown.push_back(std::stod(r.at("value")));
    EXPECT_EQ(shown, column_of(prefix, column)) << id << " " << arm;
    EXPECT_FALSE(shown.empty()) << id << " " << arm;
    checked += int(shown.size());
  }
  return checked;
}

/// The tables of two study directories, equal file by file, but for the times (seconds and CPU)
/// in parts.csv and timing-by-kind.csv.
inline void expect_same_tables(const std::filesystem::path& a, const std::filesystem::path& b) {
  for (const auto& e : std::filesystem::directory_iterator(a / "tables")) {
    const std::string name = e.path().filename().string();
    if (name == "parts.csv" || name == "timing-by-kind.csv") {
      auto ra = read_csv_cells(e.path()), rb = read_csv_cells(b / "tables" / name);
      ASSERT_EQ(ra.size(), rb.size()) << name;
      ASSERT_FALSE(ra.empty()) << name;
      const std::vector<std::string> header = ra[0];
      for (std::size_t r = 0; r < ra.size(); ++r) {
        ASSERT_EQ(ra[r].size(), rb[r].size()) << name;
        for (std::size_t c = 0; c < header.size(); ++c)
          if (r > 0 && (header[c] == "seconds" || header[c] == "cpu_s" || header[c] == "cpu_ratio"))
            ra[r][c] = rb[r][c] = "";
        EXPECT_EQ(ra[r], rb[r]) << name;
      }
      continue;
    }
    EXPECT_EQ(file_text(e.path()), file_text(b / "tables" / name)) << name;
  }
}

}  // namespace urtrace::testing
