#include "urtrace/path/gcode.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>

#include <Eigen/Geometry>

#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"

namespace urtrace {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr std::size_t kMaxMoves = 200000;

[[noreturn]] void fail_gcode(const std::string& source, int line, int column,
                             const std::string& what) {
  throw_bad_input(source + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + what);
}

struct Word {
  char letter = 0;
  double value = 0;
  std::string text;  // as written ("G01", "X-1.5")
  int column = 0;
};

// the words of one line, comments and spaces removed
std::vector<Word> words_of(std::string_view line, const std::string& source, int line_no) {
  const auto fail = [&](int column, const std::string& what) {
    fail_gcode(source, line_no, column, what);
  };
  std::vector<Word> words;
  std::size_t i = 0;
  while (i < line.size()) {
    const char c = line[i];
    if (c == ' ' || c == '\t' || c == '\r') {
      ++i;
    } else if (c == ';') {
      break;
    } else if (c == '(') {
      const std::size_t close = line.find(')', i);
      if (close == std::string_view::npos) fail(int(i + 1), "a comment '(' is never closed");
      i = close + 1;
    } else if (std::isalpha(static_cast<unsigned char>(c))) {
      Word w;
      w.letter = char(std::toupper(static_cast<unsigned char>(c)));
      w.column = int(i + 1);
      std::size_t j = i + 1;
      while (j < line.size() && (line[j] == ' ' || line[j] == '\t')) ++j;
      const std::size_t start = j;
      if (j < line.size() && (line[j] == '+' || line[j] == '-')) ++j;
      bool digits = false;
      while (j < line.size() &&
             (std::isdigit(static_cast<unsigned char>(line[j])) || line[j] == '.')) {
        digits = digits || line[j] != '.';
        ++j;
      }
      if (!digits)
        fail(w.column, std::string("the word '") + w.letter + "' has no number after it");
      const std::string number(line.substr(start, j - start));
      if (std::count(number.begin(), number.end(), '.') > 1)
        fail(w.column, "'" + std::string(1, w.letter) + number + "' is not a number");
      w.value = std::stod(number);
      w.text = std::string(1, w.letter) + number;
      words.push_back(w);
      i = j;
    } else {
      fail(int(i + 1), "unexpected character '" + std::string(1, c) + "'");
    }
  }
  return words;
}

// G and M codes compare on tenths: G90.1 is 901, G1 10
int code_of(double v) {
  return int(std::lround(v * 10));
}

struct Plane {
  int axis1, axis2, normal_axis;  // 0 = X, 1 = Y, 2 = Z
  const char* name;
};
constexpr Plane kXY{0, 1, 2, "XY (G17)"}, kZX{2, 0, 1, "ZX (G18)"}, kYZ{1, 2, 0, "YZ (G19)"};

Vec3 unit(int axis) {
  Vec3 v = Vec3::Zero();
  v[axis] = 1;
  return v;
}

}  // namespace

GcodeProgram parse_gcode(std::string_view text, const std::string& source) {
  GcodeProgram out;
  int line_no = 0;
  // noted words: one note per kind, with its first place and a count
  std::map<std::string, std::pair<std::string, int>> noted;
  std::vector<std::string> noted_order;
  const auto note = [&](const std::string& kind, int col) {
    auto it = noted.find(kind);
    if (it == noted.end()) {
      noted[kind] = {source + ":" + std::to_string(line_no) + ":" + std::to_string(col), 1};
      noted_order.push_back(kind);
    } else {
      ++it->second.second;
    }
  };

  double scale = 1e-3;  // G21: millimetres
  bool absolute = true, arc_absolute = false;
  Plane plane = kXY;
  int motion = -1;  // 0, 1, 2, 3 (G codes ×1); -1 none yet
  double feed = NAN;
  Vec3 position = Vec3::Zero();
  bool cutting = false;  // a feed move has happened: rapids are pieces from now on
  bool ended = false;

  std::size_t at = 0;
  while (at <= text.size() && !ended) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    const std::string_view line = text.substr(at, end - at);
    at = end + 1;
    ++line_no;
    const std::string_view trimmed = line.substr(0, line.find_last_not_of(" \t\r") + 1);
    if (trimmed.find_first_not_of(" \t") != std::string_view::npos &&
        trimmed[trimmed.find_first_not_of(" \t")] == '%')
      continue;
    const std::vector<Word> words = words_of(line, source, line_no);
    if (words.empty()) {
      if (end == text.size()) break;
      continue;
    }
    std::optional<double> axis[3], offset[3], radius;
    std::optional<int> move;
    int move_col = 0, first_axis_col = 0;
    for (const Word& w : words) {
      switch (w.letter) {
        case 'N':
        case 'O':
          break;
        case 'G': {
          const int g = code_of(w.value);
          switch (g) {
            case 0:
            case 10:
            case 20:
            case 30:
              if (move && *move != g / 10)
                fail_gcode(source, line_no, w.column,
                           "two motion codes on one line (" + w.text + ")");
              move = g / 10, move_col = w.column;
              break;
            case 170:
              plane = kXY;
              break;
            case 180:
              plane = kZX;
              break;
            case 190:
              plane = kYZ;
              break;
            case 200:
              scale = 0.0254;
              break;
            case 210:
              scale = 1e-3;
              break;
            case 900:
              absolute = true;
              break;
            case 910:
              absolute = false;
              break;
            case 901:
              arc_absolute = true;
              break;
            case 911:
              arc_absolute = false;
              break;
            case 940:
              break;  // feed per minute: urtrace's only feed mode
            case 40:
              note("G4 (dwell: no move; the timing does not wait)", w.column);
              break;
            case 400:
              note("G40 (cutter compensation off)", w.column);
              break;
            case 430:
            case 490:
              note("G43/G49 (tool length offset: the tool is the scenario's [tool])", w.column);
              break;
            case 540:
            case 550:
            case 560:
            case 570:
            case 580:
            case 590:
              note("G54-G59 (work offsets: the workpiece is placed by origin_m and rpy_rad)",
                   w.column);
              break;
            case 610:
            case 640:
              note("G61/G64 (path control mode: urtrace's corners are its own)", w.column);
              break;
            case 800:
              note("G80 (cancel canned cycle)", w.column);
              break;
            case 410:
            case 420:
              fail_gcode(source, line_no, w.column,
                         w.text +
                             " (cutter radius compensation) moves the tool off the "
                             "programmed path: post-process with compensation in the "
                             "path (G40) instead");
            case 50:
            case 51:
            case 52:
              fail_gcode(source, line_no, w.column,
                         w.text + " (a spline) is not read: export lines and arcs");
            case 930:
            case 950:
              fail_gcode(source, line_no, w.column,
                         w.text +
                             " (inverse-time or per-revolution feed) is not read: "
                             "feed per minute (G94) only");
            default:
              fail_gcode(source, line_no, w.column,
                         w.text +
                             " is not read (it may move the tool): urtrace reads G0-G3, "
                             "G17-G21, G90/G91, G90.1/G91.1, G94 and notes G4, G40, G43, G49, "
                             "G54-G59, G61, G64, G80");
          }
          break;
        }
        case 'M': {
          const int m = code_of(w.value);
          if (m == 20 || m == 300) {
            note("M2/M30 (program end: what follows is not read)", w.column);
            ended = true;
          } else {
            note("M codes (spindle, coolant, tool change, stops: they do not move)", w.column);
          }
          break;
        }
        case 'S':
        case 'T':
        case 'H':
        case 'D':
        case 'P':
          note(std::string(1, w.letter) + " words (spindle speed, tool, offsets, dwell time)",
               w.column);
          break;
        case 'F':
          if (!(w.value > 0))
            fail_gcode(source, line_no, w.column, "feed rate " + w.text + " must be positive");
          feed = w.value * scale / 60;
          break;
        case 'X':
        case 'Y':
        case 'Z':
          if (axis[w.letter - 'X'])
            fail_gcode(source, line_no, w.column, "two " + std::string(1, w.letter) + " words");
          axis[w.letter - 'X'] = w.value;
          if (!first_axis_col) first_axis_col = w.column;
          break;
        case 'I':
        case 'J':
        case 'K':
          offset[w.letter - 'I'] = w.value;
          if (!first_axis_col) first_axis_col = w.column;
          break;
        case 'R':
          radius = w.value;
          if (!first_axis_col) first_axis_col = w.column;
          break;
        case 'A':
        case 'B':
        case 'C':
        case 'U':
        case 'V':
        case 'W':
        case 'E':
          fail_gcode(source, line_no, w.column,
                     "axis word " + w.text +
                         " is not read: urtrace's contours move the tool in x, y, z only");
        default:
          fail_gcode(source, line_no, w.column,
                     "word " + w.text + " is not a G-code word urtrace reads");
      }
    }
    // F and the modal codes apply to this line's move, as the words came first; a feed given
    // on a line of its own changes the modal feed
    if (move) motion = *move;
    const bool moves = axis[0] || axis[1] || axis[2];
    const bool arc_words = offset[0] || offset[1] || offset[2] || radius;
    if (!moves && !arc_words) continue;
    if (motion < 0)
      fail_gcode(source, line_no, first_axis_col ? first_axis_col : words.front().column,
                 "a move with no motion mode in effect (G0, G1, G2 or G3)");
    const int col = move ? move_col : first_axis_col;
    if (arc_words && motion < 2)
      fail_gcode(source, line_no, col,
                 "I, J, K or R on a straight move (G" + std::to_string(motion) + ")");
    Vec3 target = position;
    for (int k = 0; k < 3; ++k)
      if (axis[k]) target[k] = absolute ? *axis[k] * scale : position[k] + *axis[k] * scale;
    if (out.moves.size() >= kMaxMoves)
      fail_gcode(source, line_no, col,
                 "more than " + std::to_string(kMaxMoves) + " moves, the most urtrace reads");
    GcodeMove m;
    m.line = line_no;
    m.rapid = motion == 0;
    m.feed_m_s = m.rapid ? NAN : feed;
    if (motion <= 1) {
      if (motion == 1) {
        if (!std::isfinite(feed))
          fail_gcode(source, line_no, col, "a feed move (G1) before any feed rate F");
        cutting = true;
      }
      if (m.rapid && !cutting) {  // positioning before the path starts
        position = target;
        continue;
      }
      if ((target - position).norm() < 1e-12) {
        note("moves of zero length (dropped)", col);
        continue;
      }
      m.segment = line_segment(position, target);
      out.rapids += m.rapid;
      out.lines += !m.rapid;
    } else {
      if (!std::isfinite(feed))
        fail_gcode(source, line_no, col, "an arc (G2/G3) before any feed rate F");
      cutting = true;
      const Vec3 n = unit(plane.normal_axis);
      const double along = (target - position).dot(n);
      if (std::abs(along) > 1e-9)
        fail_gcode(source, line_no, col,
                   "a helical arc (its end lies " + format_number(along / scale) + " off the " +
                       plane.name +
                       " plane of its start) is not read: split it into lines or use plane "
                       "arcs");
      for (int k = 0; k < 3; ++k)
        if (offset[k] && k != plane.axis1 && k != plane.axis2)
          fail_gcode(source, line_no, col,
                     std::string(1, char('I' + k)) + " has no meaning for an arc in the " +
                         plane.name + " plane");
      const Vec3 e1 = unit(plane.axis1), e2 = unit(plane.axis2);
      const bool ccw = motion == 3;
      const Vec3 chord = target - position;
      const double d = chord.norm();
      Vec3 center;
      if (radius) {
        if (offset[plane.axis1] || offset[plane.axis2])
          fail_gcode(source, line_no, col, "an arc with both R and I/J/K: give one");
        const double r = std::abs(*radius) * scale;
        if (d < 1e-12)
          fail_gcode(source, line_no, col,
                     "R cannot give a full circle (its start and end coincide): use I/J/K");
        if (r < d / 2 - 1e-6 - 1e-6 * d)
          fail_gcode(source, line_no, col,
                     "radius R" + format_number(*radius) + " is shorter than half the chord (" +
                         format_number(d / 2 / scale) + ")");
        const double h = std::sqrt(std::max(0.0, r * r - d * d / 4));
        const Vec3 left = n.cross(chord / d);  // to the left of the direction of travel
        // the short arc (R > 0) has its centre on the side it turns to: left for G3, right
        // for G2; the long arc (R < 0) the other side
        const double side = (ccw ? 1.0 : -1.0) * (*radius >= 0 ? 1.0 : -1.0);
        center = position + chord / 2 + side * h * left;
      } else {
        if (!offset[plane.axis1] && !offset[plane.axis2])
          fail_gcode(source, line_no, col,
                     "an arc needs its centre (I/J/K of the " + std::string(plane.name) +
                         " plane) or its radius R");
        const double o1 = offset[plane.axis1].value_or(0) * scale,
                     o2 = offset[plane.axis2].value_or(0) * scale;
        center =
            arc_absolute
                ? Vec3(position - position.dot(e1) * e1 - position.dot(e2) * e2 + o1 * e1 + o2 * e2)
                : Vec3(position + o1 * e1 + o2 * e2);
        const double r0 = (position - center).norm(), r1 = (target - center).norm();
        if (!(r0 > 1e-9)) fail_gcode(source, line_no, col, "the arc's centre lies on its start");
        if (std::abs(r1 - r0) > 1e-5 + 1e-4 * r0)
          fail_gcode(source, line_no, col,
                     "the arc's end is not on its circle: radius " + format_number(r0 / scale) +
                         " at the start, " + format_number(r1 / scale) + " at the end");
        // both ends exactly on the circle: the centre moved onto the chord's bisector
        if (d > 1e-12) {
          const Vec3 mid = position + chord / 2, b = n.cross(chord / d);
          center = mid + (center - mid).dot(b) * b;
        }
      }
      const Vec3 a = position - center, b = target - center;
      double sweep = std::atan2(n.dot(a.cross(b)), a.dot(b));  // counter-clockwise about n
      if (ccw && sweep <= 1e-12) sweep += 2 * kPi;
      if (!ccw && sweep >= -1e-12) sweep -= 2 * kPi;
      m.segment = arc_segment(position, center, n, sweep);
      m.segment.to = target;
      ++out.arcs;
    }
    out.moves.push_back(m);
    position = target;
  }
  for (const std::string& kind : noted_order) {
    const auto& [where, count] = noted.at(kind);
    out.notes.push_back(kind + ": ignored, first at " + where +
                        (count > 1 ? " (" + std::to_string(count) + " times)" : ""));
  }
  if (out.moves.empty())
    throw_bad_input(source +
                    ": no move that makes a path (G1, G2 or G3 after the positioning "
                    "rapids)");
  return out;
}

Waypoints parse_waypoints(std::string_view text, const std::string& source) {
  Waypoints w;
  int line_no = 0;
  std::size_t at = 0;
  int cx = -1, cy = -1, cz = -1, cv = -1, columns = 0;
  const auto fail = [&](const std::string& what) {
    throw_bad_input(source + ":" + std::to_string(line_no) + ": " + what);
  };
  while (at < text.size()) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    std::string line(text.substr(at, end - at));
    at = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    std::vector<std::string> cells;
    std::size_t from = 0;
    for (std::size_t comma; (comma = line.find(',', from)) != std::string::npos; from = comma + 1)
      cells.push_back(line.substr(from, comma - from));
    cells.push_back(line.substr(from));
    for (std::string& c : cells) {
      c.erase(0, c.find_first_not_of(" \t"));
      c.erase(c.find_last_not_of(" \t") + 1);
    }
    if (cx < 0) {  // the header
      columns = int(cells.size());
      for (int i = 0; i < columns; ++i) {
        const std::string& h = cells[std::size_t(i)];
        int* slot = h == "x_m"         ? &cx
                    : h == "y_m"       ? &cy
                    : h == "z_m"       ? &cz
                    : h == "speed_m_s" ? &cv
                                       : nullptr;
        if (!slot)
          fail("column '" + h +
               "' is none of x_m, y_m, z_m, speed_m_s (the header names the columns)");
        if (*slot >= 0) fail("column '" + h + "' twice");
        *slot = i;
      }
      if (cx < 0 || cy < 0 || cz < 0)
        fail("the header must name x_m, y_m and z_m (metres in the file's frame)");
      continue;
    }
    if (int(cells.size()) != columns)
      fail(std::to_string(cells.size()) + " cells, the header has " + std::to_string(columns));
    double v[4] = {0, 0, 0, 0};
    const int idx[4] = {cx, cy, cz, cv};
    for (int k = 0; k < 4; ++k) {
      if (idx[k] < 0) continue;
      const std::string& c = cells[std::size_t(idx[k])];
      std::size_t used = 0;
      try {
        v[k] = std::stod(c, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != c.size() || c.empty() || !std::isfinite(v[k]))
        fail("'" + c + "' is not a number");
    }
    if (cv >= 0 && !(v[3] > 0)) fail("speed_m_s " + format_number(v[3]) + " must be positive");
    const Vec3 p(v[0], v[1], v[2]);
    if (!w.points_m.empty() && (p - w.points_m.back()).norm() < 1e-9) {
      w.notes.push_back(source + ":" + std::to_string(line_no) +
                        ": repeats the waypoint before it: dropped");
      continue;
    }
    w.points_m.push_back(p);
    if (cv >= 0) w.speed_m_s.push_back(v[3]);
  }
  if (cx < 0) throw_bad_input(source + ": empty (a header x_m,y_m,z_m and two waypoints at least)");
  if (w.points_m.size() < 2)
    throw_bad_input(source + ": " + std::to_string(w.points_m.size()) +
                    " distinct waypoints; a contour needs two at least");
  return w;
}

}  // namespace urtrace
