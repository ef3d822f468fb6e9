#pragma once
// Contours from files: G-code's motion subset (what CAM post-processors write) and waypoint CSVs,
// read into the pieces of a path in the file's own frame, in metres.

#include <string>
#include <string_view>
#include <vector>

#include "urtrace/path/contour.hpp"

namespace urtrace {

/// One move of a G-code program: its piece (a line, or an arc of G2/G3), whether it was a rapid
/// (G0), its feed rate [m/s] (F, converted from units per minute; NaN if none was set) and the
/// program line it came from (1-based).
struct GcodeMove {
  PathSegment segment;
  bool rapid = false;
  double feed_m_s = 0;
  int line = 0;
};

struct GcodeProgram {
  std::vector<GcodeMove> moves;
  /// The words read and ignored because they do not move the tool (spindle, coolant, tool
  /// change, work offsets, ...): one line per kind, naming its first place (file:line:column)
  /// and how often it occurs.
  std::vector<std::string> notes;
  int rapids = 0, lines = 0, arcs = 0;
};

/// Reads G-code's motion subset: G0/G1 lines; G2/G3 arcs with I/J/K centres (incremental, or
/// absolute after G90.1) or R (negative R: the arc over 180°), full circles with I/J/K; G17/G18/
/// G19 planes; G20/G21 inches and millimetres; G90/G91 absolute and incremental; F per minute
/// (G94); comments in ( ) and after ;; N line numbers, O program numbers and % lines. Words that
/// do not move (M codes, S, T, H, D, G4, G40, G43, G49, G54-G59, G61, G64, G80, G94) are noted
/// and ignored; anything else that moves (cutter compensation G41/G42, splines G5, canned cycles,
/// homing, rotary axes, helical arcs, inverse-time or per-revolution feed) is refused. The path
/// starts where the rapids before the first feed move leave the tool (the program's origin if
/// there are none); later rapids are straight pieces. Throws Error(BadInput) as
/// "SOURCE:LINE:COLUMN: what is wrong" for anything it refuses.
GcodeProgram parse_gcode(std::string_view text, const std::string& source);

/// A waypoint file: a header naming x_m, y_m, z_m and optionally speed_m_s (in any order), then
/// one row of numbers per waypoint.
struct Waypoints {
  std::vector<Vec3> points_m;
  std::vector<double> speed_m_s;   ///< per waypoint, if the file has the column
  std::vector<std::string> notes;  ///< repeated waypoints dropped
};

/// Reads a waypoint CSV; a waypoint that repeats the one before it is dropped with a note.
/// Throws Error(BadInput) as "SOURCE:LINE: what is wrong".
Waypoints parse_waypoints(std::string_view text, const std::string& source);

}  // namespace urtrace
