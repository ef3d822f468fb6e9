#pragma once
// The report page as data (sections of tables, figures and text) and its rendering into one HTML
// file; helpers shared by the run pages and the study page: number cells that name their source,
// decimated plot series, obstacle traces and the arm-replay data from forward kinematics.

#include <filesystem>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "urtrace/robot/kinematics.hpp"
#include "urtrace/robot/robot_model.hpp"

namespace urtrace::report {

/// One table cell. A number cell shows value × scale with `digits` significant digits and names
/// where the value comes from (`source`: "summary.json#/metrics/ec_max_m" or
/// "tables/t.csv#row=2&column=kp"), so a test can check it against that file.
struct Cell {
  std::string text;
  bool number = false;
  double value = 0;
  double scale = 1;
  int digits = 4;
  std::string source;
  std::string css;   ///< extra class
  std::string href;  ///< a text cell's link (a relative path), if any
};
Cell text_cell(std::string text, std::string css = "");
Cell number_cell(double value, double scale, int digits, std::string source);
/// The number at `pointer` in `json` (read from `file`), or a "—" text cell if it is absent or
/// not a number.
Cell json_cell(const nlohmann::json& json, const std::string& file, const std::string& pointer,
               double scale = 1, int digits = 4);

struct Table {
  std::string id, title, caption, command, csv;
  std::vector<std::string> head;
  std::vector<std::vector<Cell>> rows;
};

/// A figure: `data` is what the viewer draws ({"kind": "plotly", "traces", "layout"} or
/// {"kind": "replay3d", ...}); the writer adds the id.
struct Figure {
  std::string id, title, caption, command, csv;
  nlohmann::json data;
};

/// Raw HTML (already escaped) between items.
struct Html {
  std::string html;
};

struct Section {
  std::string id, title;
  std::vector<std::variant<Table, Figure, Html>> items;
};

struct Page {
  std::string title;
  std::vector<std::string> lead;  ///< lines under the title (HTML)
  std::vector<Section> sections;
  int tables() const;
  int figures() const;
};

/// The whole page: the HTML skeleton with the data inlined, and the CSS, plotly and the viewer
/// inlined too, or, with `asset_dir` (a relative URL path), loaded from the copies there
/// (write_assets), so that many pages of one study share one copy.
std::string render_page(const Page& page, const std::string& asset_dir = "");

/// Writes the CSS, plotly and the viewer into `dir` for pages rendered with an asset_dir.
void write_assets(const std::filesystem::path& dir);

std::string html_escape(std::string_view text);
/// `v` with `digits` significant digits (%.*g), "—" for NaN.
std::string format_sig(double v, int digits);
/// A JSON pointer token with '~' and '/' escaped (RFC 6901).
std::string pointer_token(std::string_view key);
/// `v` rounded to 6 significant digits, so the inlined plot data stays small.
double round6(double v);

/// A plotly line: x against y × yscale, min-max decimated to about 2 × buckets points (every
/// bucket keeps its lowest and highest sample, so peaks survive). NaN samples are dropped.
nlohmann::json line_trace(const std::string& name, const std::vector<double>& x,
                          const std::vector<double>& y, double yscale = 1, int buckets = 700);
/// Indices 0..n-1 thinned by a stride to at most `max_points` (the last one kept).
std::vector<std::size_t> stride_indices(std::size_t n, std::size_t max_points);
/// A plotly scatter3d line through the rows `idx` of x, y, z.
nlohmann::json line3d_trace(const std::string& name, const std::vector<double>& x,
                            const std::vector<double>& y, const std::vector<double>& z,
                            const std::vector<std::size_t>& idx);
/// Plotly traces drawing obstacles (the format `plan` writes in its summary): spheres and
/// capsules as parametric surfaces, boxes as meshes.
nlohmann::json obstacle_traces(const nlohmann::json& obstacles);
/// A plotly figure from traces and a layout.
nlohmann::json plotly(nlohmann::json traces, nlohmann::json layout);
/// Layout of a 3D plot in metres with equal axes.
nlohmann::json layout3d();
/// Layout of an x/y plot with axis titles.
nlohmann::json layout2d(const std::string& x_title, const std::string& y_title, bool log_y = false);

/// One run of an arm replay: the joint angles q[i] at times t[i] [s], sampled at `fps` frames per
/// second of t; per frame the world end points of the robot's six link capsules and the flange
/// position, all from forward kinematics on the robot table.
nlohmann::json replay_run(const RobotModel& robot, const std::string& label,
                          const std::string& color, const std::vector<double>& t,
                          const std::vector<Joints>& q, double fps = 25);
/// The clock of a replay of n planned configurations (no time of their own): 0 to 5 s evenly.
std::vector<double> replay_clock(std::size_t n);
/// A replay figure over `runs` (replay_run), with extra `lines` ({label, color, points: flat
/// xyz}) and `obstacles` (plan's format) drawn still.
nlohmann::json replay_figure(const RobotModel& robot, nlohmann::json runs, nlohmann::json lines,
                             const nlohmann::json& obstacles);
/// A still line of a replay figure.
nlohmann::json replay_line(const std::string& label, const std::string& color,
                           const std::vector<double>& x, const std::vector<double>& y,
                           const std::vector<double>& z, std::size_t max_points = 1500,
                           double opacity = 1);

/// The colour of series i (a fixed palette).
std::string palette(int i);

}  // namespace urtrace::report
