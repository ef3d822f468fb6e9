// The page of an export (`urtrace report OUT.summary.json`): what the robot will be sent, measured
// against every limit it was checked on — peaks per joint against their bounds, the flange's speed,
// the set-points' own contour error, the arm's clearance and, for URScript, its knots.

#include <string>
#include <vector>

#include "pages.hpp"
#include "urtrace/io/format.hpp"

namespace urtrace::report {
namespace {

using nlohmann::json;

std::string str(const json& j, const char* key) {
  return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : std::string();
}

struct Bound {
  const char* label;
  const char* peak;   // pointer of the peaks (per joint)
  const char* limit;  // pointer of the limits (per joint, or one for all with `scalar`)
  bool scalar;
  const char* unit;
};

const Bound kBounds[] = {
    {"speed", "/peaks/speed_rad_s/", "/limits/speed_max_rad_s/", false, "rad/s"},
    {"acceleration", "/peaks/accel_rad_s2/", "/limits/accel_max_rad_s2", true, "rad/s²"},
    {"jerk", "/peaks/jerk_rad_s3/", "/limits/jerk_max_rad_s3", true, "rad/s³"},
    {"torque", "/peaks/torque_Nm/", "/limits/torque_max_Nm/", false, "N·m"}};

std::string limit_pointer(const Bound& b, int j) {
  return b.scalar ? std::string(b.limit) : b.limit + std::to_string(j);
}

double number_at(const json& s, const std::string& pointer) {
  const json::json_pointer p(pointer);
  return s.contains(p) && s.at(p).is_number() ? s.at(p).get<double>() : NAN;
}

// what every table and figure of the page shares: the summary, its file name and the command
struct Source {
  const json& s;
  std::string file, command;
};

Table peaks_table(const Source& src) {
  Table t;
  t.id = "peaks";
  t.title = "Peaks per joint and their bounds";
  t.caption =
      "The largest |speed|, |acceleration|, |jerk| and inverse-dynamics |torque| of each joint "
      "on the signal the robot follows (set-points and the quintic between them), the bound it "
      "was checked against, and the peak as a share of it.";
  t.command = src.command;
  t.csv = src.file;
  t.head = {"quantity", "joint 1", "joint 2", "joint 3", "joint 4", "joint 5", "joint 6"};
  for (const Bound& b : kBounds) {
    std::vector<Cell> peak{text_cell(std::string("peak ") + b.label + " [" + b.unit + "]")};
    std::vector<Cell> bound{text_cell(std::string("bound [") + b.unit + "]")};
    std::vector<Cell> share{text_cell("peak / bound [%]")};
    for (int j = 0; j < 6; ++j) {
      const std::string pp = b.peak + std::to_string(j), lp = limit_pointer(b, j);
      peak.push_back(json_cell(src.s, src.file, pp));
      bound.push_back(json_cell(src.s, src.file, lp));
      const double v = number_at(src.s, pp), l = number_at(src.s, lp);
      Cell c = number_cell(v / l, 100, 3, src.file + "#" + pp + " / " + src.file + "#" + lp);
      if (v / l > 0.9) c.css = "near-limit";
      share.push_back(c);
    }
    t.rows.push_back(peak);
    t.rows.push_back(bound);
    t.rows.push_back(share);
  }
  return t;
}

Table flange_table(const Source& src) {
  const json& s = src.s;
  const std::string& file = src.file;
  Table t;
  t.id = "tool";
  t.title = "The flange, the payload and the followed signal";
  t.caption =
      "The flange's largest speed on the followed signal against the tool-speed bound (set it "
      "to the robot's safety configuration), the payload against the rating, and the largest "
      "distance of the followed signal from the run's own samples.";
  t.command = src.command;
  t.csv = file;
  t.head = {"quantity", "value", "bound", "unit"};
  t.rows.push_back({text_cell("peak tool speed"), json_cell(s, file, "/peaks/tool_speed_m_s"),
                    json_cell(s, file, "/limits/tool_speed_max_m_s"), text_cell("m/s")});
  t.rows.push_back({text_cell("payload"), json_cell(s, file, "/limits/payload_kg"),
                    json_cell(s, file, "/limits/payload_max_kg"), text_cell("kg")});
  t.rows.push_back({text_cell("followed signal vs the run's samples"),
                    json_cell(s, file, "/resampling_error_max_rad"), text_cell("—"),
                    text_cell("rad")});
  if (s.contains("knots"))
    t.rows.push_back({text_cell("knots' set-points vs the run's spline"),
                      json_cell(s, file, "/knots/set_points_vs_run_spline_max_rad"),
                      json_cell(s, file, "/knots/tolerance_rad"), text_cell("rad")});
  return t;
}

Figure peaks_figure(const Source& src) {
  json traces = json::array();
  std::vector<std::string> joints;
  for (int j = 1; j <= 6; ++j) joints.push_back("joint " + std::to_string(j));
  int k = 0;
  for (const Bound& b : kBounds) {
    std::vector<double> share;
    for (int j = 0; j < 6; ++j)
      share.push_back(round6(100 * number_at(src.s, b.peak + std::to_string(j)) /
                             number_at(src.s, limit_pointer(b, j))));
    traces.push_back({{"type", "bar"},
                      {"name", b.label},
                      {"x", joints},
                      {"y", share},
                      {"marker", {{"color", palette(k++)}}}});
  }
  const double tool = 100 * number_at(src.s, "/peaks/tool_speed_m_s") /
                      number_at(src.s, "/limits/tool_speed_max_m_s");
  traces.push_back({{"type", "bar"},
                    {"name", "tool speed"},
                    {"x", {"flange"}},
                    {"y", {round6(tool)}},
                    {"marker", {{"color", palette(k)}}}});
  json layout = layout2d("joint (and the flange)", "peak / bound [%]");
  layout["barmode"] = "group";
  layout["shapes"] = {{{"type", "line"},
                       {"xref", "paper"},
                       {"x0", 0},
                       {"x1", 1},
                       {"y0", 100},
                       {"y1", 100},
                       {"line", {{"dash", "dash"}, {"color", "#b00020"}}}}};
  Figure f;
  f.id = "peaks-share";
  f.title = "How close each joint comes to its bounds";
  f.caption =
      "Each joint's peak speed, acceleration, jerk and torque, and the flange's speed, as a "
      "share of the bound the export was checked against (the dashed line is the bound).";
  f.command = src.command;
  f.csv = src.file;
  f.data = plotly(traces, layout);
  return f;
}

Table contour_error_table(const Source& src) {
  const json& s = src.s;
  const std::string& file = src.file;
  Table t;
  t.id = "contour-error";
  t.title = "The set-points' own contour error";
  t.caption =
      "The flange's distance from the run's contour at the set-points, on the quintic the robot "
      "follows between them, and on straight joint-space lines between them (a controller that "
      "interpolates linearly); a whole-arm path has no contour. The robot's own servo error "
      "comes on top.";
  t.command = src.command;
  t.csv = file;
  t.head = {"where", "max [µm]", "mean [µm]"};
  t.rows.push_back({text_cell("at the set-points"),
                    json_cell(s, file, "/contour_error/set_points_max_m", 1e6),
                    json_cell(s, file, "/contour_error/set_points_mean_m", 1e6)});
  t.rows.push_back({text_cell("between them (followed quintic)"),
                    json_cell(s, file, "/contour_error/between_max_m", 1e6),
                    json_cell(s, file, "/contour_error/between_mean_m", 1e6)});
  t.rows.push_back({text_cell("between them (straight joint lines)"),
                    json_cell(s, file, "/contour_error/linear_between_max_m", 1e6),
                    text_cell("—")});
  return t;
}

Table clearance_table(const Source& src) {
  Table t;
  t.id = "clearance";
  t.title = "The whole arm's clearance";
  t.caption =
      "The smallest distance of the arm's link capsules from the run's obstacles on the "
      "followed signal, and when (no obstacles: not checked).";
  t.command = src.command;
  t.csv = src.file;
  t.head = {"obstacles", "min clearance [mm]", "at [s]"};
  t.rows.push_back({json_cell(src.s, src.file, "/arm_clearance/obstacles", 1, 6),
                    json_cell(src.s, src.file, "/arm_clearance/min_m", 1e3),
                    json_cell(src.s, src.file, "/arm_clearance/at_s")});
  return t;
}

Table knots_table(const Source& src) {
  Table t;
  t.id = "knots";
  t.title = "The URScript program's knots";
  t.caption =
      "The program carries these knots and interpolates the quintic between them on the robot "
      "at every control step; their spline stays within the tolerance of every run sample.";
  t.command = src.command;
  t.csv = src.file;
  t.head = {"knots", "tolerance [rad]", "closest [s]", "farthest apart [s]"};
  t.rows.push_back({json_cell(src.s, src.file, "/knots/count", 1, 6),
                    json_cell(src.s, src.file, "/knots/tolerance_rad"),
                    json_cell(src.s, src.file, "/knots/spacing_min_s"),
                    json_cell(src.s, src.file, "/knots/spacing_max_s")});
  return t;
}

}  // namespace

Page export_page(const std::filesystem::path& summary_path, const json& s) {
  const Source src{s, summary_path.filename().string(),
                   "urtrace report " + shell_word(summary_path.lexically_normal().string())};
  const json& run = s.at("run");
  Page page;
  page.title =
      "export: " + str(s, "format") + " of " + str(run, "kind") + " '" + str(run, "scenario") + "'";
  page.lead.push_back(html_escape(str(run, "robot")) + " at " +
                      html_escape(s.at("robot_rate_hz").dump()) + " Hz, " +
                      html_escape(str(s, "trajectory")) + " trajectory, " +
                      html_escape(s.at("set_points").dump()) + " set-points over " +
                      html_escape(format_sig(s.at("duration_s").get<double>(), 6)) + " s, " +
                      html_escape(s.at("bytes").dump()) + " bytes; every check passed");
  if (s.contains("warning")) page.lead.push_back("warning: " + html_escape(str(s, "warning")));

  page.sections.push_back(Section{"limits",
                                  "Peaks against the limits",
                                  {peaks_table(src), flange_table(src), peaks_figure(src)}});
  Section path{
      "path", "The set-points on the path", {contour_error_table(src), clearance_table(src)}};
  if (s.contains("knots")) path.items.push_back(knots_table(src));
  page.sections.push_back(path);

  Section settings{"settings", "What was assumed", {}};
  settings.items.push_back(Html{
      "<p>" + html_escape(str(s, "resampling")) + "</p><p>" + html_escape(str(s, "assumptions")) +
      (s.contains("gains") ? "</p><p>gains: " + html_escape(str(s, "gains")) : std::string()) +
      "</p>"});
  page.sections.push_back(settings);
  return page;
}

}  // namespace urtrace::report
