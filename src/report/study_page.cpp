// The study's whole report, from the study.json that `urtrace paper` writes (its contract is in
// docs/architecture.md): settings and machine, tables, figures, claims, deviations and parts.

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "csv.hpp"
#include "pages.hpp"
#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"

namespace urtrace::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
const char* const kStudy = "study.json";

[[noreturn]] void missing(const std::string& where, const std::string& field) {
  throw_bad_input(std::string(kStudy) + ": " + where + ": no field '" + field + "'");
}

std::string need_string(const json& j, const std::string& where, const char* key) {
  if (!j.contains(key) || !j[key].is_string()) missing(where, key);
  return j[key].get<std::string>();
}

std::string opt_string(const json& j, const char* key) {
  return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : "";
}

std::string text_of(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_null()) return "—";
  if (v.is_number()) return format_sig(v.get<double>(), 4);
  if (v.is_array()) {
    std::string s;
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + text_of(v[i]);
    return s;
  }
  return v.dump();
}

// the display unit of a column from its SI suffix: lengths in µm, mm or m by their size
struct Unit {
  std::string label;
  double scale = 1;
};

Unit unit_of(const std::string& column, const std::vector<double>& values) {
  auto ends = [&](const char* suffix) {
    const std::string s(suffix);
    return column.size() > s.size() && column.compare(column.size() - s.size(), s.size(), s) == 0;
  };
  if (ends("_m")) {
    std::vector<double> a;
    for (double v : values)
      if (std::isfinite(v) && v != 0) a.push_back(std::abs(v));
    double median = 1;
    if (!a.empty()) {
      std::nth_element(a.begin(), a.begin() + long(a.size() / 2), a.end());
      median = a[a.size() / 2];
    }
    if (median < 1e-3) return {column.substr(0, column.size() - 2) + " [µm]", 1e6};
    if (median < 1) return {column.substr(0, column.size() - 2) + " [mm]", 1e3};
    return {column.substr(0, column.size() - 2) + " [m]", 1};
  }
  if (ends("_Nm")) return {column.substr(0, column.size() - 3) + " [N·m]", 1};
  if (ends("_rad")) return {column.substr(0, column.size() - 4) + " [rad]", 1};
  if (ends("_s")) return {column.substr(0, column.size() - 2) + " [s]", 1};
  if (ends("_pct")) return {column.substr(0, column.size() - 4) + " [%]", 1};
  return {column, 1};
}

// a header in words with the unit unit_of chose for its column: "mean e_c" and "ec_mean [µm]"
// give "mean e_c [µm]"
std::string with_unit(const std::string& words, const std::string& unit_label) {
  const std::size_t at = unit_label.rfind(" [");
  return at == std::string::npos ? words : words + unit_label.substr(at);
}

// a source pointer with "{column}" replaced by row r's cell of that column ("/gains/{gain}/0")
std::string fill_row(std::string pointer, const Csv& csv, std::size_t r) {
  for (std::size_t open = pointer.find('{'); open != std::string::npos;
       open = pointer.find('{', open)) {
    const std::size_t close = pointer.find('}', open);
    if (close == std::string::npos) break;
    const int c = csv.require(pointer.substr(open + 1, close - open - 1));
    const std::string& cell = csv.cells[r][std::size_t(c)];
    pointer.replace(open, close - open + 1, cell);
    open += cell.size();
  }
  return pointer;
}

bool numeric_column(const Csv& csv, int c) {
  bool any = false;
  for (const auto& row : csv.cells) {
    double v;
    if (row[std::size_t(c)].empty()) continue;
    if (!parse_cell(row[std::size_t(c)], v)) return false;
    any = true;
  }
  return any;
}

// the dirs of the study's parts by name, for cells traced to a part's summary
std::map<std::string, std::string> part_dirs(const json& study) {
  std::map<std::string, std::string> dirs;
  for (const auto& p : study.value("parts", json::array()))
    if (p.contains("name") && p.contains("dir")) dirs[p["name"].get<std::string>()] = p["dir"];
  return dirs;
}

Table csv_table(const fs::path& dir, const json& entry, const std::string& where,
                const std::map<std::string, std::string>& parts) {
  Table t;
  t.id = need_string(entry, where, "id");
  t.title = opt_string(entry, "title");
  t.caption = opt_string(entry, "caption");
  t.command = opt_string(entry, "command");
  t.csv = need_string(entry, where, "csv");
  const Csv csv = read_csv(dir / t.csv);
  const std::string part_column = opt_string(entry, "part_column");
  const int pc = part_column.empty() ? -1 : csv.require(part_column);
  const json sources = entry.value("sources", json::object());
  const json labels = entry.value("labels", json::object());
  std::vector<Unit> units;
  std::vector<bool> numeric;
  for (std::size_t c = 0; c < csv.header.size(); ++c) {
    numeric.push_back(numeric_column(csv, int(c)));
    units.push_back(numeric.back() ? unit_of(csv.header[c], csv.numbers(int(c)))
                                   : Unit{csv.header[c], 1});
    t.head.push_back(labels.contains(csv.header[c])
                         ? with_unit(labels[csv.header[c]].get<std::string>(), units.back().label)
                         : units.back().label);
  }
  for (std::size_t r = 0; r < csv.rows(); ++r) {
    std::vector<Cell> row;
    for (std::size_t c = 0; c < csv.header.size(); ++c) {
      const std::string& cell = csv.cells[r][c];
      double v;
      if (!numeric[c] || !parse_cell(cell, v)) {
        row.push_back(text_cell(cell.empty() ? "—" : cell));
        continue;
      }
      std::string source = t.csv + "#row=" + std::to_string(r + 1) + "&column=" + csv.header[c];
      const std::string& name = csv.header[c];
      // a row of a part (an empty part cell: a row of the paper's own values) names the
      // part's summary.json, or with the prefix "part.json:" its part.json
      const std::string part = pc >= 0 ? csv.cells[r][std::size_t(pc)] : std::string();
      if (!part.empty() && sources.contains(name) && sources[name].is_string()) {
        const auto it = parts.find(part);
        if (it == parts.end())
          throw_bad_input(t.csv + ":" + std::to_string(r + 2) + ": column '" + part_column +
                          "': '" + part + "' is not a part of " + kStudy);
        std::string pointer = fill_row(sources[name].get<std::string>(), csv, r),
                    file = "summary.json";
        if (pointer.rfind("part.json:", 0) == 0) {
          file = "part.json";
          pointer = pointer.substr(10);
        }
        source = it->second + "/" + file + "#" + pointer;
      }
      row.push_back(number_cell(v, units[c].scale, 5, source));
    }
    t.rows.push_back(row);
  }
  return t;
}

// the series of a figure: one per distinct value of the group column within each facet (in order
// of appearance); a facet is one value of the facet column, drawn on its own y axis
struct Series {
  std::string name, facet;
  std::vector<std::size_t> rows;
};

std::vector<Series> groups(const Csv& csv, const std::string& group, const std::string& facet) {
  std::vector<Series> out;
  const int g = group.empty() ? -1 : csv.require(group);
  const int f = facet.empty() ? -1 : csv.require(facet);
  std::map<std::pair<std::string, std::string>, std::size_t> index;
  for (std::size_t r = 0; r < csv.rows(); ++r) {
    const std::string name = g < 0 ? "" : csv.cells[r][std::size_t(g)];
    const std::string fv = f < 0 ? "" : csv.cells[r][std::size_t(f)];
    auto it = index.find({fv, name});
    if (it == index.end()) {
      it = index.emplace(std::make_pair(fv, name), out.size()).first;
      out.push_back({name, fv, {}});
    }
    out[it->second].rows.push_back(r);
  }
  return out;
}

// the facets in order of appearance
std::vector<std::string> facets_of(const std::vector<Series>& series) {
  std::vector<std::string> out;
  for (const Series& s : series)
    if (std::find(out.begin(), out.end(), s.facet) == out.end()) out.push_back(s.facet);
  return out;
}

// every trace of a facet on its own y axis, the facets stacked top to bottom over one x axis;
// each axis titled by `labels[facet]` (or "facet: y_title"). Side by side instead (categorical
// x axes, each facet its own categories): each facet its own x axis, titled by its label, and its
// own y axis titled `y_title`.
void stack_facets(json& traces, const std::vector<int>& facet_of, json& layout,
                  const std::vector<std::string>& facets, const json& labels,
                  const std::string& y_title, bool log_y, bool side_by_side = false) {
  const std::size_t n = facets.size();
  if (n < 2) return;
  const double gap = 0.05;
  const auto label = [&](std::size_t k) {
    return labels.contains(facets[k]) ? labels[facets[k]].get<std::string>() : facets[k];
  };
  if (side_by_side) {
    const json x0 = layout["xaxis"];
    for (std::size_t k = 0; k < n; ++k) {
      const std::string i = k == 0 ? "" : std::to_string(k + 1);
      json x = x0, y = {{"anchor", "x" + i}, {"title", {{"text", y_title}}}};
      x["domain"] = {double(k) / double(n) + (k ? gap / 2 : 0),
                     double(k + 1) / double(n) - (k + 1 < n ? gap / 2 : 0)};
      x["anchor"] = "y" + i;
      x["title"]["text"] = label(k);
      if (log_y) y["type"] = "log";
      layout["xaxis" + i] = x;
      layout["yaxis" + i] = y;
    }
    for (std::size_t t = 0; t < traces.size(); ++t)
      if (facet_of[t] > 0) {
        traces[t]["xaxis"] = "x" + std::to_string(facet_of[t] + 1);
        traces[t]["yaxis"] = "y" + std::to_string(facet_of[t] + 1);
      }
    return;
  }
  for (std::size_t k = 0; k < n; ++k) {
    const std::string key = k == 0 ? "yaxis" : "yaxis" + std::to_string(k + 1);
    json axis = {
        {"domain",
         {std::max(0.0, 1 - double(k + 1) / double(n) + gap / 2),
          std::min(1.0, 1 - double(k) / double(n) - gap / 2)}},
        {"anchor", "x"},
        {"title", {{"text", labels.contains(facets[k]) ? label(k) : facets[k] + ": " + y_title}}}};
    if (log_y) axis["type"] = "log";
    layout[key] = axis;
  }
  for (std::size_t i = 0; i < traces.size(); ++i)
    if (facet_of[i] > 0) traces[i]["yaxis"] = "y" + std::to_string(facet_of[i] + 1);
  layout["xaxis"]["anchor"] = "y" + std::to_string(n);
  layout["height"] = int(230 * n + 90);
}

std::vector<double> pick(const std::vector<double>& v, const std::vector<std::size_t>& rows) {
  std::vector<double> out;
  out.reserve(rows.size());
  for (std::size_t r : rows) out.push_back(v[r]);
  return out;
}

std::vector<std::string> y_columns(const json& entry, const std::string& where) {
  if (!entry.contains("y")) missing(where, "y");
  std::vector<std::string> ys;
  if (entry["y"].is_string()) ys.push_back(entry["y"]);
  if (entry["y"].is_array())
    for (const auto& y : entry["y"]) ys.push_back(y.get<std::string>());
  if (ys.empty()) missing(where, "y");
  return ys;
}

std::string rgba(const std::string& hex, double alpha) {
  const int r = std::stoi(hex.substr(1, 2), nullptr, 16),
            g = std::stoi(hex.substr(3, 2), nullptr, 16),
            b = std::stoi(hex.substr(5, 2), nullptr, 16);
  return "rgba(" + std::to_string(r) + "," + std::to_string(g) + "," + std::to_string(b) + "," +
         format_sig(alpha, 3) + ")";
}

json obstacles_for(const fs::path& dir, const json& entry) {
  if (entry.contains("obstacles") && entry["obstacles"].is_array()) return entry["obstacles"];
  const std::string from = opt_string(entry, "obstacles_from");
  if (from.empty()) return json::array();
  const json s = read_json(dir / from / "summary.json");
  return s.value("obstacles", json::array());
}

Figure replay_entry(const fs::path& dir, const json& entry, const std::string& where) {
  Figure f;
  if (!entry.contains("runs") || !entry["runs"].is_array() || entry["runs"].empty())
    missing(where, "runs");
  const RobotModel& robot = robot_model(entry.value("robot", std::string("ur5")));
  const json labels = entry.value("labels", json::array());
  json runs = json::array(), lines = json::array();
  for (std::size_t i = 0; i < entry["runs"].size(); ++i) {
    const std::string run = entry["runs"][i].get<std::string>();
    const std::string label = i < labels.size() ? labels[i].get<std::string>() : run;
    const std::string color = palette(int(i));
    if (fs::exists(dir / run / "log.csv")) {
      const Csv log = read_csv(dir / run / "log.csv", 2);
      runs.push_back(replay_run(robot, label, color, log.numbers("t_s"), joint_rows(log)));
      lines.push_back(replay_line(label + ": desired contour", "#777777", log.numbers("xd_m"),
                                  log.numbers("yd_m"), log.numbers("zd_m"), 1500, 0.6));
    } else if (fs::exists(dir / run / "path.csv")) {
      const Csv path = read_csv(dir / run / "path.csv", 1);
      if (path.column("q1_rad") >= 0) {
        const auto q = joint_rows(path);
        runs.push_back(replay_run(robot, label, color, replay_clock(q.size()), q, 30));
      }
      lines.push_back(replay_line(label, color, path.numbers("x_m"), path.numbers("y_m"),
                                  path.numbers("z_m"), 1500, 0.9));
    } else {
      throw_bad_input(std::string(kStudy) + ": " + where + ": run '" + run +
                      "' has neither log.csv nor path.csv");
    }
  }
  if (runs.empty())
    throw_bad_input(std::string(kStudy) + ": " + where + ": no run has joint angles to replay");
  f.data = replay_figure(robot, runs, lines, obstacles_for(dir, entry));
  return f;
}

Figure csv_figure(const fs::path& dir, const json& entry, const std::string& where) {
  const std::string type = need_string(entry, where, "type");
  if (type == "replay3d") return replay_entry(dir, entry, where);
  const std::string csv_name = need_string(entry, where, "csv");
  const Csv csv = read_csv(dir / csv_name);
  const std::string group = opt_string(entry, "group");
  const auto series = groups(csv, group, opt_string(entry, "facet"));
  const std::vector<std::string> facets = facets_of(series);
  const bool log_y = entry.value("log_y", false);
  json traces = json::array();
  json layout;
  // 2D figures: each trace's facet, one colour and one legend entry per series name
  std::vector<int> facet_of;
  std::map<std::string, int> colour_of;
  std::string y_title;
  const auto add = [&](json trace, const Series& s, const std::string& label, int colour = -1) {
    const auto known = colour_of.find(label);
    const bool first = known == colour_of.end();
    const int c = colour >= 0 ? colour : first ? int(colour_of.size()) : known->second;
    if (first) colour_of[label] = c;
    if (!trace.contains("line") || !trace["line"].contains("color"))
      trace["line"]["color"] = palette(c);
    if (trace.contains("marker")) trace["marker"]["color"] = trace["line"]["color"];
    if (!first || facets.size() > 1) trace["legendgroup"] = label;
    if (!first) trace["showlegend"] = false;
    traces.push_back(std::move(trace));
    facet_of.push_back(int(std::find(facets.begin(), facets.end(), s.facet) - facets.begin()));
  };

  if (type == "lines" || type == "step" || type == "band") {
    const std::string xc = need_string(entry, where, "x");
    const auto ys = y_columns(entry, where);
    const auto x = csv.numbers(xc);
    const Unit xu = unit_of(xc, x);
    std::vector<double> first = csv.numbers(ys[0]);
    const Unit yu = unit_of(ys[0], first);
    y_title = entry.contains("y_words") ? with_unit(entry["y_words"].get<std::string>(), yu.label)
                                        : entry.value("y_label", yu.label);
    std::vector<double> xs = x;
    for (double& v : xs) v *= xu.scale;
    for (const Series& s : series) {
      if (type == "band") {
        if (!entry.contains("band") || !entry["band"].is_array() || entry["band"].size() != 2)
          missing(where, "band");
        const auto lo = csv.numbers(entry["band"][0].get<std::string>());
        const auto hi = csv.numbers(entry["band"][1].get<std::string>());
        const std::string label = s.name.empty() ? ys[0] : s.name;
        const int c = colour_of.count(label) ? colour_of[label] : int(colour_of.size());
        json l = line_trace(label + " low", pick(xs, s.rows), pick(lo, s.rows), yu.scale);
        json h = line_trace(label + " high", pick(xs, s.rows), pick(hi, s.rows), yu.scale);
        l["line"] = h["line"] = {{"width", 0}, {"color", palette(c)}};
        l["showlegend"] = h["showlegend"] = false;
        h["fill"] = "tonexty";
        h["fillcolor"] = rgba(palette(c), 0.2);
        traces.push_back(l);
        facet_of.push_back(int(std::find(facets.begin(), facets.end(), s.facet) - facets.begin()));
        traces.push_back(h);
        facet_of.push_back(facet_of.back());
        add(line_trace(label, pick(xs, s.rows), pick(first, s.rows), yu.scale), s, label, c);
      } else {
        int dash = 0;
        for (const std::string& yc : ys) {
          const std::string label = s.name.empty()  ? yc
                                    : ys.size() > 1 ? s.name + " " + yc
                                                    : s.name;
          json tr = line_trace(label, pick(xs, s.rows), pick(csv.numbers(yc), s.rows), yu.scale);
          if (ys.size() > 1 && series.size() > 1 && dash)
            tr["line"]["dash"] = dash == 1 ? "dot" : "dash";
          ++dash;
          add(tr, s, label);
        }
      }
    }
    layout = layout2d(entry.value("x_label", xu.label), y_title, log_y);
  } else if (type == "bars") {
    const std::string xc = need_string(entry, where, "x");
    const auto ys = y_columns(entry, where);
    const int xi = csv.require(xc);
    const Unit yu = unit_of(ys[0], csv.numbers(ys[0]));
    y_title = entry.value("y_label", yu.label);
    for (const Series& s : series)
      for (const std::string& yc : ys) {
        const auto v = csv.numbers(yc);
        json xs = json::array(), vs = json::array();
        for (std::size_t r : s.rows) {
          xs.push_back(csv.cells[r][std::size_t(xi)]);
          vs.push_back(round6(v[r] * yu.scale));
        }
        const std::string label = s.name.empty() ? yc : ys.size() > 1 ? s.name + " " + yc : s.name;
        add({{"type", "bar"}, {"name", label}, {"x", xs}, {"y", vs}, {"marker", json::object()}}, s,
            label);
        traces.back().erase("line");
      }
    layout = layout2d(entry.value("x_label", xc), y_title, log_y);
    layout["barmode"] = "group";
    layout["xaxis"]["type"] = "category";
  } else if (type == "paired") {
    // per-seed values of the arms of a paired comparison: one line per seed across the arms
    const std::string xc = need_string(entry, where, "x");
    const auto ys = y_columns(entry, where);
    const int xi = csv.require(xc);
    const auto v = csv.numbers(ys[0]);
    const Unit yu = unit_of(ys[0], v);
    y_title = entry.value("y_label", yu.label);
    for (const Series& s : series) {
      json xs = json::array(), vs = json::array();
      for (std::size_t r : s.rows) {
        xs.push_back(csv.cells[r][std::size_t(xi)]);
        vs.push_back(std::isfinite(v[r]) ? json(round6(v[r] * yu.scale)) : json());
      }
      add({{"type", "scatter"},
           {"mode", "lines+markers"},
           {"name", s.name},
           {"x", xs},
           {"y", vs},
           {"line", {{"width", 1}}},
           {"marker", {{"size", 7}}}},
          s, s.name);
    }
    layout = layout2d(entry.value("x_label", xc), y_title, log_y);
    layout["xaxis"]["type"] = "category";
  } else if (type == "path2d") {
    // a planar path in its plane, equal axes, the obstacles as circles
    const std::string xc = need_string(entry, where, "x"), yc = need_string(entry, where, "y");
    const auto x = csv.numbers(xc), y = csv.numbers(yc);
    y_title = yc;
    for (const Series& s : series) {
      json tr = line_trace(s.name.empty() ? "path" : s.name, pick(x, s.rows), pick(y, s.rows));
      tr["line"]["width"] = 2;
      add(tr, s, s.name);
    }
    layout = layout2d(entry.value("x_label", xc), entry.value("y_label", yc));
    layout["yaxis"]["scaleanchor"] = "x";
    layout["yaxis"]["scaleratio"] = 1;
    layout["xaxis"]["constrain"] = "domain";  // equal axes shrink the plot, not pad its range
    layout["height"] = 520;
    json shapes = json::array();
    for (const auto& o : obstacles_for(dir, entry)) {
      if (o.value("type", "sphere") != "sphere") continue;
      const double cx = o.at("center_m").at(0).get<double>(),
                   cy = o.at("center_m").at(1).get<double>(), r = o.at("radius_m").get<double>();
      shapes.push_back({{"type", "circle"},
                        {"xref", "x"},
                        {"yref", "y"},
                        {"x0", round6(cx - r)},
                        {"x1", round6(cx + r)},
                        {"y0", round6(cy - r)},
                        {"y1", round6(cy + r)},
                        {"fillcolor", "rgba(208,64,64,0.35)"},
                        {"line", {{"color", "#d04040"}}}});
    }
    layout["shapes"] = shapes;

  } else if (type == "path3d") {
    const std::string xc = need_string(entry, where, "x"), zc = need_string(entry, where, "z");
    const std::string yc = entry.contains("y") && entry["y"].is_array()
                               ? y_columns(entry, where)[0]
                               : need_string(entry, where, "y");
    const auto x = csv.numbers(xc), y = csv.numbers(yc), z = csv.numbers(zc);
    int k = 0;
    for (const Series& sr : series) {
      std::vector<std::size_t> idx;
      for (std::size_t i : stride_indices(sr.rows.size(), 2000)) idx.push_back(sr.rows[i]);
      json tr = line3d_trace(sr.name.empty() ? "path" : sr.name, x, y, z, idx);
      tr["line"] = {{"color", palette(k++)}, {"width", 4}};
      traces.push_back(tr);
    }
    for (auto& o : obstacle_traces(obstacles_for(dir, entry))) traces.push_back(o);
    layout = layout3d();
  } else if (type == "surface") {
    const std::string xc = need_string(entry, where, "x"), zc = need_string(entry, where, "z");
    const std::string yc = entry.contains("y") && entry["y"].is_array()
                               ? y_columns(entry, where)[0]
                               : need_string(entry, where, "y");
    const auto x = csv.numbers(xc), y = csv.numbers(yc), z = csv.numbers(zc);
    std::set<double> xs(x.begin(), x.end()), ys(y.begin(), y.end());
    std::vector<double> xv(xs.begin(), xs.end()), yv(ys.begin(), ys.end());
    std::vector<std::vector<double>> grid(yv.size(), std::vector<double>(xv.size(), NAN));
    for (std::size_t r = 0; r < csv.rows(); ++r) {
      const auto i = std::size_t(std::lower_bound(xv.begin(), xv.end(), x[r]) - xv.begin());
      const auto j = std::size_t(std::lower_bound(yv.begin(), yv.end(), y[r]) - yv.begin());
      grid[j][i] = z[r];
    }
    const bool log_z = entry.value("log_z", false);
    json zj = json::array(), xj = json::array(), yj = json::array();
    for (const auto& row : grid) {
      json rj = json::array();
      for (double v : row)
        rj.push_back(!std::isfinite(v) || (log_z && v <= 0)
                         ? json()
                         : json(round6(log_z ? std::log10(v) : v)));
      zj.push_back(rj);
    }
    for (double v : xv) xj.push_back(round6(v));
    for (double v : yv) yj.push_back(round6(v));
    traces.push_back({{"type", "surface"},
                      {"name", zc},
                      {"x", xj},
                      {"y", yj},
                      {"z", zj},
                      {"colorscale", "Viridis"}});
    layout = layout3d();
    layout["scene"]["aspectmode"] = "manual";
    layout["scene"]["aspectratio"] = {{"x", 1}, {"y", 1}, {"z", 0.6}};
    layout["scene"]["zaxis"]["title"]["text"] = log_z ? "log10 " + zc : zc;
  } else {
    throw_bad_input(
        std::string(kStudy) + ": " + where + ": type '" + type +
        "' is none of lines, step, band, bars, paired, path2d, path3d, surface, replay3d");
  }
  if (!facet_of.empty())
    stack_facets(traces, facet_of, layout, facets, entry.value("facet_labels", json::object()),
                 y_title, log_y, type == "paired");
  Figure f;
  f.data = plotly(traces, layout);
  return f;
}

// a claim's verdict, coloured by its class (verdict-holds, verdict-does-not-hold, ...)
Cell verdict_cell(const json& claim) {
  const std::string verdict = opt_string(claim, "verdict");
  std::string css = "verdict-";
  for (char ch : verdict) css += ch == ' ' ? '-' : ch;
  return text_cell(verdict, css);
}

// claim i's number `key` (times `scale`), traced to its place in study.json; a dash if absent
Cell claim_number(const json& claims, std::size_t i, const char* key, double scale = 1) {
  const json& c = claims[i];
  if (!c.contains(key) || !c[key].is_number()) return text_cell("—");
  return number_cell(c[key].get<double>(), scale, 3,
                     std::string(kStudy) + "#/claims/" + std::to_string(i) + "/" + key);
}

// the claims in one screen: each claim's verdict, effect and observations; the whole evidence is
// in claims_table below it
Table claims_summary_table(const json& claims, const std::string& csv) {
  Table t;
  t.id = "claims-summary";
  t.title = "The paper's claims: verdicts";
  t.caption =
      "Each claim's verdict, its effect (the deciding test's median paired difference, in % of "
      "the better arm; the minimal effect of interest is 5 %) and its observations; the tests, "
      "p-values and reasons are in the table below.";
  t.csv = csv.empty() ? kStudy : csv;
  t.head = {"claim", "verdict", "effect [%]", "n"};
  for (std::size_t i = 0; i < claims.size(); ++i)
    t.rows.push_back({text_cell(opt_string(claims[i], "id") + " " + opt_string(claims[i], "claim")),
                      verdict_cell(claims[i]), claim_number(claims, i, "effect_rel", 100),
                      claim_number(claims, i, "n")});
  return t;
}

Table claims_table(const json& claims, const std::string& csv) {
  Table t;
  t.id = "claims";
  t.title = "The paper's claims, tested";
  t.caption =
      "Every claim of the paper (its §1–4) with urtrace's evidence, the test, its p-value (raw: "
      "the largest of its tests', and Holm-corrected over the claims), its effect (the median of "
      "the paired differences, in % of the better arm) with the bootstrap confidence interval of "
      "that difference, and the verdict.";
  t.csv = kStudy;
  t.head = {"claim", "section",  "figures",    "urtrace's figures",    "test",    "n",
            "p",     "p (Holm)", "effect [%]", "CI of the difference", "verdict", "reason"};
  for (std::size_t i = 0; i < claims.size(); ++i) {
    const json& c = claims[i];
    const json ci = c.value("ci", json());
    std::string ci_text = "—";
    if (ci.is_array() && ci.size() == 2 && ci[0].is_number() && ci[1].is_number())
      ci_text = "[" + format_sig(ci[0].get<double>(), 4) + ", " +
                format_sig(ci[1].get<double>(), 4) + "]";
    t.rows.push_back({text_cell(opt_string(c, "claim")), text_cell(opt_string(c, "section")),
                      text_cell(text_of(c.value("figures", json("")))),
                      text_cell(opt_string(c, "urtrace")), text_cell(opt_string(c, "test")),
                      claim_number(claims, i, "n"), claim_number(claims, i, "p"),
                      claim_number(claims, i, "p_holm"), claim_number(claims, i, "effect_rel", 100),
                      text_cell(ci_text), verdict_cell(c), text_cell(opt_string(c, "reason"))});
  }
  if (!csv.empty()) t.csv = csv;
  return t;
}

// the rows of a flat object: numbers as cells traced to `pointer` in study.json, the rest as text
std::vector<std::vector<Cell>> object_rows(const json& obj, const std::string& pointer,
                                           int digits) {
  std::vector<std::vector<Cell>> rows;
  for (const auto& [key, value] : obj.items()) {
    if (value.is_number())
      rows.push_back({text_cell(key),
                      number_cell(value.get<double>(), 1, digits,
                                  std::string(kStudy) + "#" + pointer + "/" + pointer_token(key))});
    else
      rows.push_back({text_cell(key), text_cell(text_of(value))});
  }
  return rows;
}

Section overview_section(const json& study) {
  const json settings = study.value("settings", json::object());
  Section overview{"overview", "Settings, machine and run time", {}};
  Table t;
  t.id = "timing";
  t.title = "Run time against its floor";
  t.caption =
      "The study's wall time against its floor: its own rollout count × the bare "
      "mj_step time ÷ cores, measured in the same run.";
  t.csv = kStudy;
  t.head = {"quantity", "value"};
  t.rows = object_rows(study.value("timing", json::object()), "/timing", 5);
  overview.items.push_back(t);
  Table e;
  e.id = "environment";
  e.title = "Software and machine";
  e.caption = "The versions and the machine the study ran on.";
  e.csv = kStudy;
  e.head = {"item", "value"};
  e.rows = object_rows(study.value("environment", json::object()), "/environment", 6);
  overview.items.push_back(e);
  Table s;
  s.id = "study-settings";
  s.title = "Settings and budgets";
  s.caption = "Seeds per compared cell and the budgets every part used.";
  s.csv = kStudy;
  s.head = {"setting", "value"};
  for (const auto& [key, value] : settings.items()) {
    if (value.is_object()) {
      for (const auto& [k2, v2] : value.items())
        s.rows.push_back({text_cell(key + "." + k2), text_cell(text_of(v2))});
    } else {
      s.rows.push_back({text_cell(key), text_cell(text_of(value))});
    }
  }
  overview.items.push_back(s);
  return overview;
}

// the study's CSV tables; the claims, deviations and parts come from study.json itself (their own
// tables), so only their CSVs' links are kept, in `own_csv`
Section tables_section(const fs::path& dir, const json& study,
                       const std::map<std::string, std::string>& parts,
                       std::map<std::string, std::string>& own_csv) {
  Section tables{"tables", "Tables", {}};
  const json table_list = study.value("tables", json::array());
  for (std::size_t i = 0; i < table_list.size(); ++i) {
    const std::string id = table_list[i].value("id", std::to_string(i));
    if (id == "claims" || id == "deviations" || id == "parts") {
      own_csv[id] = opt_string(table_list[i], "csv");
      continue;
    }
    tables.items.push_back(csv_table(dir, table_list[i], "tables[" + id + "]", parts));
  }
  return tables;
}

// the study's figures; the claims' spread figures ("spread_<claim>") go with the claims instead
bool spread_figure(const json& entry) {
  return entry.value("id", "").rfind("spread_", 0) == 0;
}

Section figures_section(const fs::path& dir, const json& study,
                        const std::map<std::string, std::string>& parts, bool spread) {
  Section figures{"figures", "Figures", {}};
  const json figure_list = study.value("figures", json::array());
  for (std::size_t i = 0; i < figure_list.size(); ++i) {
    const json& entry = figure_list[i];
    if (spread_figure(entry) != spread) continue;
    const std::string where = "figures[" + entry.value("id", std::to_string(i)) + "]";
    Figure f = csv_figure(dir, entry, where);
    f.id = need_string(entry, where, "id");
    f.title = opt_string(entry, "title");
    f.caption = opt_string(entry, "caption");
    f.command = opt_string(entry, "command");
    f.csv = opt_string(entry, "csv");
    const bool replay = entry.value("type", "") == "replay3d";
    if (replay) f.csv.clear();
    figures.items.push_back(f);
    if (replay && entry.contains("csv")) {
      json as_table = entry;
      as_table["id"] = f.id + "-table";
      as_table["title"] = f.title + ": the cases";
      as_table["caption"] = "Per case: " + opt_string(entry, "caption");
      figures.items.push_back(csv_table(dir, as_table, where, parts));
    }
  }
  return figures;
}

Table deviations_table(const json& study, const std::string& csv) {
  Table t;
  t.id = "deviations-table";
  t.title = "Where urtrace departs from the paper, and why";
  t.caption = "Each departure, what the paper says, what urtrace does and the consequence.";
  t.csv = kStudy;
  t.head = {"topic", "paper", "urtrace", "consequence"};
  for (const auto& d : study.value("deviations", json::array()))
    t.rows.push_back({text_cell(opt_string(d, "topic")), text_cell(opt_string(d, "paper")),
                      text_cell(opt_string(d, "urtrace")),
                      text_cell(opt_string(d, "consequence"))});
  if (!csv.empty()) t.csv = csv;
  return t;
}

Table parts_table(const fs::path& dir, const json& study, const std::string& csv) {
  Table t;
  t.id = "parts-table";
  t.title = "The study's runs";
  t.caption =
      "Every part's run directory (each one what track, tune, plan or step writes), linked to "
      "its own page where the study's report wrote one, the command and its wall time.";
  t.csv = kStudy;
  t.head = {"part", "kind", "directory", "command", "wall time [s]"};
  const json list = study.value("parts", json::array());
  for (std::size_t i = 0; i < list.size(); ++i) {
    const json& p = list[i];
    Cell seconds = text_cell("—");
    if (p.contains("seconds") && p["seconds"].is_number())
      seconds = number_cell(p["seconds"].get<double>(), 1, 4,
                            std::string(kStudy) + "#/parts/" + std::to_string(i) + "/seconds");
    // the part's own page, where `urtrace report` wrote one (the directory links it)
    Cell where = text_cell(opt_string(p, "dir"));
    std::error_code ec;
    if (!where.text.empty() && fs::exists(dir / where.text / "report.html", ec))
      where.href = "./" + where.text + "/report.html";
    t.rows.push_back({text_cell(opt_string(p, "name")), text_cell(opt_string(p, "kind")), where,
                      text_cell(opt_string(p, "command")), seconds});
  }
  if (!csv.empty()) t.csv = csv;
  return t;
}

}  // namespace

Page study_page(const fs::path& dir, const json& study) {
  Page page;
  const json settings = study.value("settings", json::object());
  const json env = study.value("environment", json::object());
  page.title = "urtrace paper study";
  page.lead.push_back(
      "Integration of DE with PDC-APF for contour path planning of a UR5 (Appl. Sci. 2021, 11, "
      "6532), reproduced and tested by urtrace " +
      html_escape(opt_string(study, "urtrace_version")) + ".");
  page.lead.push_back(html_escape(std::to_string(settings.value("seeds", 0)) + " seeds per cell" +
                                  (settings.value("quick", false) ? ", --quick budgets" : "") +
                                  "; machine " + opt_string(env, "machine") + ", " +
                                  std::to_string(env.value("cores", 0)) + " cores"));

  // the claims first (what a reader came for), the settings, machine and run time last
  const auto parts = part_dirs(study);
  std::map<std::string, std::string> own_csv;
  Section tables = tables_section(dir, study, parts, own_csv);
  const json claims_json = study.value("claims", json::array());
  Section claims{"claims", "Claims", {}};
  claims.items.push_back(claims_summary_table(claims_json, own_csv["claims"]));
  claims.items.push_back(claims_table(claims_json, own_csv["claims"]));
  for (auto& item : figures_section(dir, study, parts, true).items)
    claims.items.push_back(std::move(item));
  page.sections.push_back(claims);
  page.sections.push_back(std::move(tables));
  page.sections.push_back(figures_section(dir, study, parts, false));
  Section deviations{"deviations", "Deviations from the paper", {}};
  deviations.items.push_back(deviations_table(study, own_csv["deviations"]));
  page.sections.push_back(deviations);
  Section runs{"parts", "Parts: every run of the study", {}};
  runs.items.push_back(parts_table(dir, study, own_csv["parts"]));
  page.sections.push_back(runs);
  page.sections.push_back(overview_section(study));
  return page;
}

}  // namespace urtrace::report
