#include "page.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <Eigen/Geometry>

#include "urtrace/io/format.hpp"
#include "urtrace/report/report.hpp"
#include "urtrace/version.hpp"

namespace urtrace::report {

Cell text_cell(std::string text, std::string css) {
  Cell c;
  c.text = std::move(text);
  c.css = std::move(css);
  return c;
}

Cell number_cell(double value, double scale, int digits, std::string source) {
  Cell c;
  c.number = true;
  c.value = value;
  c.scale = scale;
  c.digits = digits;
  c.text = format_sig(value * scale, digits);
  c.source = std::move(source);
  return c;
}

Cell json_cell(const nlohmann::json& j, const std::string& file, const std::string& pointer,
               double scale, int digits) {
  const nlohmann::json::json_pointer p(pointer);
  if (!j.contains(p) || !j.at(p).is_number()) return text_cell("—");
  return number_cell(j.at(p).get<double>(), scale, digits, file + "#" + pointer);
}

int Page::tables() const {
  int n = 0;
  for (const Section& s : sections)
    for (const auto& item : s.items) n += std::holds_alternative<Table>(item);
  return n;
}

int Page::figures() const {
  int n = 0;
  for (const Section& s : sections)
    for (const auto& item : s.items) n += std::holds_alternative<Figure>(item);
  return n;
}

std::string html_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char ch : text) {
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += ch;
    }
  }
  return out;
}

std::string format_sig(double v, int digits) {
  if (std::isnan(v)) return "—";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string pointer_token(std::string_view key) {
  std::string out;
  for (char ch : key) {
    if (ch == '~')
      out += "~0";
    else if (ch == '/')
      out += "~1";
    else
      out += ch;
  }
  return out;
}

double round6(double v) {
  if (!std::isfinite(v) || v == 0) return v;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return std::strtod(buf, nullptr);
}

namespace {

nlohmann::json rounded(const std::vector<double>& v, const std::vector<std::size_t>& idx,
                       double scale = 1) {
  nlohmann::json a = nlohmann::json::array();
  for (std::size_t i : idx) a.push_back(round6(v[i] * scale));
  return a;
}

// a script's text (the bundled assets, never a user string) inlined into <script>: "</script" in
// any case would end the element early
std::string script_safe(std::string_view js) {
  std::string out;
  out.reserve(js.size());
  for (std::size_t i = 0; i < js.size(); ++i) {
    const auto starts = [&](std::string_view w) {
      if (js.size() - i < w.size()) return false;
      for (std::size_t k = 0; k < w.size(); ++k)
        if (std::tolower(static_cast<unsigned char>(js[i + k])) != w[k]) return false;
      return true;
    };
    if (js[i] == '<' && starts("</script")) {
      out += "<\\/";
      ++i;  // the '/'
    } else {
      out += js[i];
    }
  }
  return out;
}

// JSON inlined into <script type="application/json">: every '<', '>' and '&' as a \u escape, so
// no user string in it (a scenario, obstacle or file name) can close or restart an element
std::string json_script_safe(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (char ch : json) {
    if (ch == '<')
      out += "\\u003c";
    else if (ch == '>')
      out += "\\u003e";
    else if (ch == '&')
      out += "\\u0026";
    else
      out += ch;
  }
  return out;
}

// the repro line under every item: the command and a link to the data
std::string repro(const std::string& command, const std::string& csv) {
  std::string h;
  if (!command.empty())
    h += "<p class=\"repro\">reproduce: <code>" + html_escape(command) + "</code></p>";
  if (!csv.empty())
    h += "<p class=\"repro\">data: <a href=\"" + html_escape(csv) + "\">" + html_escape(csv) +
         "</a></p>";
  return h;
}

std::string render_table(const Table& t) {
  std::string h = "<div class=\"item table\" id=\"" + html_escape(t.id) + "\">";
  if (!t.title.empty()) h += "<h3>" + html_escape(t.title) + "</h3>";
  if (!t.caption.empty()) h += "<p class=\"caption\">" + html_escape(t.caption) + "</p>";
  h += "<div class=\"scroll\"><table class=\"data\"><thead><tr>";
  for (std::size_t c = 0; c < t.head.size(); ++c)
    h += std::string("<th") + (c == 0 ? " class=\"text\"" : "") + ">" + html_escape(t.head[c]) +
         "</th>";
  h += "</tr></thead><tbody>";
  for (const auto& row : t.rows) {
    h += "<tr>";
    for (const Cell& c : row) {
      if (c.number) {
        h += "<td data-value=\"" + format_double(c.value) + "\" data-scale=\"" +
             format_double(c.scale) + "\" data-digits=\"" + std::to_string(c.digits) + "\"";
        if (!c.source.empty()) h += " data-source=\"" + html_escape(c.source) + "\"";
        h += ">" + html_escape(c.text) + "</td>";
      } else {
        const std::string text = c.href.empty() ? html_escape(c.text)
                                                : "<a href=\"" + html_escape(c.href) + "\">" +
                                                      html_escape(c.text) + "</a>";
        h += "<td class=\"text" + (c.css.empty() ? "" : " " + html_escape(c.css)) + "\">" + text +
             "</td>";
      }
    }
    h += "</tr>";
  }
  h += "</tbody></table></div>" + repro(t.command, t.csv) + "</div>\n";
  return h;
}

std::string render_figure(const Figure& f) {
  const bool replay = f.data.value("kind", "") == "replay3d";
  std::string h = "<div class=\"item figure\" id=\"" + html_escape(f.id) + "\">";
  if (!f.title.empty()) h += "<h3>" + html_escape(f.title) + "</h3>";
  h += std::string("<div class=\"") + (replay ? "replay" : "plot") + "\" data-figure=\"" +
       html_escape(f.id) + "\"></div>";
  if (!f.caption.empty()) h += "<p class=\"caption\">" + html_escape(f.caption) + "</p>";
  h += repro(f.command, f.csv) + "</div>\n";
  return h;
}

}  // namespace

namespace {
constexpr const char* kAssets[] = {"report.css", "plotly.js", "viewer.js"};
}  // namespace

void write_assets(const std::filesystem::path& dir) {
  ensure_directory(dir);
  for (const char* name : kAssets) write_file_atomic(dir / name, std::string(report_asset(name)));
}

std::string render_page(const Page& page, const std::string& asset_dir) {
  nlohmann::json figures = nlohmann::json::array();
  std::string body;
  for (const Section& s : page.sections) {
    body += "<section id=\"" + html_escape(s.id) + "\"><h2>" + html_escape(s.title) + "</h2>\n";
    for (const auto& item : s.items) {
      if (const Table* t = std::get_if<Table>(&item)) body += render_table(*t);
      if (const Html* x = std::get_if<Html>(&item)) body += x->html + "\n";
      if (const Figure* f = std::get_if<Figure>(&item)) {
        body += render_figure(*f);
        nlohmann::json d = f->data;
        d["id"] = f->id;
        figures.push_back(std::move(d));
      }
    }
    body += "</section>\n";
  }
  std::string toc = "<nav class=\"toc\">";
  for (const Section& s : page.sections)
    toc += "<a href=\"#" + html_escape(s.id) + "\">" + html_escape(s.title) + "</a>";
  toc += "</nav>\n";
  std::string lead;
  for (const std::string& l : page.lead) lead += "<p>" + l + "</p>";
  const nlohmann::json data = {{"figures", figures}};

  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n";
  h += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  h += "<meta name=\"generator\" content=\"urtrace " URTRACE_VERSION "\">\n";
  h += "<title>" + html_escape(page.title) + "</title>\n";
  const std::string at = asset_dir.empty() ? "" : html_escape(asset_dir) + "/";
  if (asset_dir.empty())
    h += "<style>\n" + std::string(report_asset("report.css")) + "</style>\n";
  else
    h += "<link rel=\"stylesheet\" href=\"" + at + "report.css\">\n";
  h += "</head><body>\n<header class=\"page\"><h1>" + html_escape(page.title) + "</h1>" + lead +
       "</header>\n" + toc + "<main>\n" + body + "</main>\n";
  h += "<script id=\"urtrace-data\" type=\"application/json\">" + json_script_safe(data.dump()) +
       "</script>\n";
  for (const char* js : {"plotly.js", "viewer.js"})
    h += asset_dir.empty() ? "<script>\n" + script_safe(report_asset(js)) + "\n</script>\n"
                           : "<script src=\"" + at + js + "\"></script>\n";
  h += "</body></html>\n";
  return h;
}

nlohmann::json line_trace(const std::string& name, const std::vector<double>& x,
                          const std::vector<double>& y, double yscale, int buckets) {
  std::vector<std::size_t> idx;
  const std::size_t n = std::min(x.size(), y.size());
  std::vector<std::size_t> finite;
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(y[i]) && std::isfinite(x[i])) finite.push_back(i);
  if (finite.size() <= std::size_t(2 * buckets)) {
    idx = finite;
  } else {
    const std::size_t m = finite.size();
    for (int b = 0; b < buckets; ++b) {
      const std::size_t lo = m * std::size_t(b) / std::size_t(buckets);
      const std::size_t hi = m * std::size_t(b + 1) / std::size_t(buckets);
      std::size_t imin = finite[lo], imax = finite[lo];
      for (std::size_t k = lo; k < hi; ++k) {
        if (y[finite[k]] < y[imin]) imin = finite[k];
        if (y[finite[k]] > y[imax]) imax = finite[k];
      }
      idx.push_back(std::min(imin, imax));
      if (imin != imax) idx.push_back(std::max(imin, imax));
    }
  }
  return {{"type", "scatter"},
          {"mode", "lines"},
          {"name", name},
          {"x", rounded(x, idx)},
          {"y", rounded(y, idx, yscale)}};
}

std::vector<std::size_t> stride_indices(std::size_t n, std::size_t max_points) {
  std::vector<std::size_t> idx;
  if (n == 0) return idx;
  const std::size_t stride = std::max<std::size_t>(1, (n + max_points - 1) / max_points);
  for (std::size_t i = 0; i < n; i += stride) idx.push_back(i);
  if (idx.back() != n - 1) idx.push_back(n - 1);
  return idx;
}

nlohmann::json line3d_trace(const std::string& name, const std::vector<double>& x,
                            const std::vector<double>& y, const std::vector<double>& z,
                            const std::vector<std::size_t>& idx) {
  return {{"type", "scatter3d"},  {"mode", "lines"},      {"name", name},
          {"x", rounded(x, idx)}, {"y", rounded(y, idx)}, {"z", rounded(z, idx)}};
}

namespace {

Vec3 vec3(const nlohmann::json& a) {
  return Vec3(a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>());
}

// a parametric sphere (or a capsule's cap and cylinder) as one plotly surface
nlohmann::json surface_of(const std::vector<std::vector<Vec3>>& grid, const std::string& name,
                          bool legend) {
  nlohmann::json x = nlohmann::json::array(), y = x, z = x;
  for (const auto& row : grid) {
    nlohmann::json rx = nlohmann::json::array(), ry = rx, rz = rx;
    for (const Vec3& p : row) {
      rx.push_back(round6(p.x()));
      ry.push_back(round6(p.y()));
      rz.push_back(round6(p.z()));
    }
    x.push_back(rx), y.push_back(ry), z.push_back(rz);
  }
  return {{"type", "surface"},
          {"name", name},
          {"x", x},
          {"y", y},
          {"z", z},
          {"showscale", false},
          {"opacity", 0.55},
          {"colorscale", {{0, "#d04040"}, {1, "#d04040"}}},
          {"showlegend", legend},
          {"hoverinfo", "name"}};
}

}  // namespace

nlohmann::json obstacle_traces(const nlohmann::json& obstacles) {
  nlohmann::json traces = nlohmann::json::array();
  if (!obstacles.is_array()) return traces;
  constexpr double pi = std::numbers::pi;
  constexpr int n = 16;
  for (const auto& o : obstacles) {
    const std::string type = o.value("type", "sphere");
    const std::string name = "obstacle " + o.value("name", "");
    if (type == "sphere" || type == "capsule") {
      const double r = o.at("radius_m").get<double>();
      Vec3 a, b;
      if (type == "sphere")
        a = b = vec3(o.at("center_m"));
      else
        a = vec3(o.at("from_m")), b = vec3(o.at("to_m"));
      // the capsule's axis frame: w along a-b, u and v across
      Vec3 w = b - a;
      w = w.norm() > 1e-12 ? Vec3(w.normalized()) : Vec3::UnitZ();
      const Vec3 u = (std::abs(w.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX()).cross(w).normalized();
      const Vec3 v = w.cross(u);
      std::vector<std::vector<Vec3>> grid;
      for (int i = 0; i <= n; ++i) {
        // polar angle from -w to +w; the lower half around a, the upper around b
        const double th = pi * i / n;
        const Vec3& c = th < pi / 2 ? a : b;
        std::vector<Vec3> row;
        for (int k = 0; k <= 2 * n; ++k) {
          const double ph = pi * k / n;
          row.push_back(
              c + r * (-std::cos(th) * w + std::sin(th) * (std::cos(ph) * u + std::sin(ph) * v)));
        }
        grid.push_back(row);
      }
      traces.push_back(surface_of(grid, name, traces.empty()));
    } else {
      const Vec3 c = vec3(o.at("center_m")), h = vec3(o.at("half_extents_m"));
      Mat3 R = Mat3::Identity();
      if (o.contains("rotation"))
        for (int i = 0; i < 3; ++i)
          for (int k = 0; k < 3; ++k) R(i, k) = o["rotation"][i][k].get<double>();
      nlohmann::json x = nlohmann::json::array(), y = x, z = x;
      for (int corner = 0; corner < 8; ++corner) {
        const Vec3 s((corner & 1) ? 1 : -1, (corner & 2) ? 1 : -1, (corner & 4) ? 1 : -1);
        const Vec3 p = c + R * s.cwiseProduct(h);
        x.push_back(round6(p.x())), y.push_back(round6(p.y())), z.push_back(round6(p.z()));
      }
      traces.push_back({{"type", "mesh3d"},
                        {"name", name},
                        {"x", x},
                        {"y", y},
                        {"z", z},
                        {"alphahull", 0},
                        {"color", "#d04040"},
                        {"opacity", 0.55},
                        {"showlegend", traces.empty()}});
    }
  }
  return traces;
}

namespace {

void extend(const nlohmann::json& v, double& lo, double& hi) {
  if (v.is_array()) {
    for (const auto& e : v) extend(e, lo, hi);
  } else if (v.is_number()) {
    lo = std::min(lo, v.get<double>());
    hi = std::max(hi, v.get<double>());
  }
}

// a 3D scene's aspect from its data, no axis flatter than a fifth of the longest (a planar
// contour keeps some height, and plotly's "data" aspect would squash it to a line)
void fit_aspect(nlohmann::json& layout, const nlohmann::json& traces) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (const auto& t : traces)
    for (int a = 0; a < 3; ++a)
      if (t.contains(std::string(1, char('x' + a))))
        extend(t[std::string(1, char('x' + a))], lo[a], hi[a]);
  double longest = 0;
  for (int a = 0; a < 3; ++a) longest = std::max(longest, hi[a] - lo[a]);
  if (!(longest > 0)) return;
  nlohmann::json ratio;
  for (int a = 0; a < 3; ++a) {
    const std::string axis(1, char('x' + a));
    const double span = hi[a] - lo[a];
    ratio[axis] = std::max(span, 0.2 * longest) / longest;
    // a flat axis spans a fifth of the longest around its data: micrometre wiggles stay flat
    if (span < 0.2 * longest) {
      const double mid = (lo[a] + hi[a]) / 2;
      layout["scene"][axis + "axis"]["range"] = {mid - 0.1 * longest, mid + 0.1 * longest};
    }
  }
  layout["scene"]["aspectmode"] = "manual";
  layout["scene"]["aspectratio"] = ratio;
  layout["scene"]["camera"] = {{"eye", {{"x", 0.9}, {"y", -1.2}, {"z", 0.75}}}};
}

}  // namespace

nlohmann::json plotly(nlohmann::json traces, nlohmann::json layout) {
  if (layout.contains("scene") && layout["scene"].value("aspectmode", "") == "data")
    fit_aspect(layout, traces);
  return {{"kind", "plotly"}, {"traces", std::move(traces)}, {"layout", std::move(layout)}};
}

nlohmann::json layout3d() {
  const nlohmann::json axis = {{"title", {{"text", ""}}}};
  return {{"height", 520},
          {"scene",
           {{"aspectmode", "data"},
            {"xaxis", {{"title", {{"text", "x [m]"}}}}},
            {"yaxis", {{"title", {{"text", "y [m]"}}}}},
            {"zaxis", {{"title", {{"text", "z [m]"}}}}}}},
          {"margin", {{"l", 0}, {"r", 0}, {"t", 0}, {"b", 0}}}};
}

nlohmann::json layout2d(const std::string& x_title, const std::string& y_title, bool log_y) {
  nlohmann::json l = {{"xaxis", {{"title", {{"text", x_title}}}}},
                      {"yaxis", {{"title", {{"text", y_title}}}}}};
  if (log_y) l["yaxis"]["type"] = "log";
  return l;
}

nlohmann::json replay_run(const RobotModel& robot, const std::string& label,
                          const std::string& color, const std::vector<double>& t,
                          const std::vector<Joints>& q, double fps) {
  nlohmann::json times = nlohmann::json::array(), seg = nlohmann::json::array(),
                 tool = nlohmann::json::array();
  double next = -1e300;
  for (std::size_t i = 0; i < t.size() && i < q.size(); ++i) {
    if (t[i] < next && i + 1 != t.size()) continue;
    next = t[i] + 1.0 / fps;
    times.push_back(round6(t[i]));
    const auto frames = link_frames(robot, q[i]);
    for (int b = 0; b < 6; ++b) {
      Vec3 from, to;
      capsule_segment(robot, frames, q[i], b, from, to);
      for (int k = 0; k < 3; ++k) seg.push_back(round6(from[k]));
      for (int k = 0; k < 3; ++k) seg.push_back(round6(to[k]));
    }
    for (int k = 0; k < 3; ++k) tool.push_back(round6(frames[6].p[k]));
  }
  return {{"label", label}, {"color", color}, {"t", times}, {"seg", seg}, {"tool", tool}};
}

std::vector<double> replay_clock(std::size_t n) {
  std::vector<double> t(n, 0.0);
  for (std::size_t i = 1; i < n; ++i) t[i] = 5.0 * double(i) / double(n - 1);
  return t;
}

nlohmann::json replay_figure(const RobotModel& robot, nlohmann::json runs, nlohmann::json lines,
                             const nlohmann::json& obstacles) {
  nlohmann::json radii = nlohmann::json::array();
  for (const LinkCapsule& c : robot.capsules) radii.push_back(c.radius_m);
  // the camera looks at the arm's working space: the shoulder, reach from it
  const double reach = std::abs(robot.a[1]) + std::abs(robot.a[2]) + robot.d[3];
  return {{"kind", "replay3d"},
          {"robot", robot.name},
          {"radii", radii},
          {"runs", std::move(runs)},
          {"lines", std::move(lines)},
          {"obstacles", obstacles.is_array() ? obstacles : nlohmann::json::array()},
          {"center", {0.0, 0.0, robot.d[0]}},
          {"extent", reach}};
}

nlohmann::json replay_line(const std::string& label, const std::string& color,
                           const std::vector<double>& x, const std::vector<double>& y,
                           const std::vector<double>& z, std::size_t max_points, double opacity) {
  nlohmann::json pts = nlohmann::json::array();
  for (std::size_t i : stride_indices(std::min({x.size(), y.size(), z.size()}), max_points)) {
    pts.push_back(round6(x[i]));
    pts.push_back(round6(y[i]));
    pts.push_back(round6(z[i]));
  }
  return {{"label", label}, {"color", color}, {"points", pts}, {"opacity", opacity}};
}

std::string palette(int i) {
  static const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                 "#9467bd", "#8c564b", "#e377c2", "#17becf"};
  return colors[((i % 8) + 8) % 8];
}

}  // namespace urtrace::report
