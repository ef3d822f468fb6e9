#include "urtrace/path/blend.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "urtrace/error.hpp"
#include "urtrace/io/json.hpp"

namespace urtrace {

void to_json(nlohmann::json& j, const CornerBlend& b) {
  j = {{"corner", b.corner},
       {"point_m", json_array(b.point_m)},
       {"turn_deg", b.turn_rad * 180 / std::numbers::pi},
       {"tolerance_m", b.tolerance_m},
       {"deviation_m", b.deviation_m},
       {"radius_m", b.radius_m},
       {"length_m", b.length_m},
       {"shrunk", b.shrunk},
       {"status", b.status}};
}

std::vector<PathSegment> polyline_pieces(const std::vector<Vec3>& points) {
  std::vector<PathSegment> pieces;
  for (std::size_t i = 0; i + 1 < points.size(); ++i)
    pieces.push_back(line_segment(points[i], points[i + 1]));
  return pieces;
}

std::vector<PathSegment> blend_corners(const std::vector<PathSegment>& pieces, double tolerance_m,
                                       std::vector<CornerBlend>* report) {
  if (!(tolerance_m > 0) || !std::isfinite(tolerance_m))
    throw_bad_input("blend: the tolerance must be positive, got " + std::to_string(tolerance_m));
  const std::size_t n = pieces.size();
  std::vector<double> trim_start(n, 0), trim_end(n, 0);
  std::vector<std::optional<PathSegment>> blend(n);  // after piece i
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const PathSegment &a = pieces[i], &b = pieces[i + 1];
    const Vec3 ta = a.tangent(1), tb = b.tangent(0);
    const double turn = std::acos(std::clamp(ta.dot(tb), -1.0, 1.0));
    if (turn < 1e-9) continue;  // colinear pieces, arcs that meet tangentially
    CornerBlend c;
    c.corner = int(i + 1);
    c.point_m = a.to;
    c.turn_rad = turn;
    c.tolerance_m = tolerance_m;
    if (a.arc || b.arc) {
      c.status = "not a line pair";
    } else if (turn > std::numbers::pi - 1e-9) {
      c.status = "reversal";
    } else {
      const double half = turn / 2;
      double r = tolerance_m / (1 / std::cos(half) - 1), d = r * std::tan(half);
      // never past the middle of either piece, so neighbouring blends cannot overlap
      const double room = 0.5 * std::min(a.length_m(), b.length_m());
      if (d > room) d = room, r = d / std::tan(half), c.shrunk = true;
      const Vec3 axis = ta.cross(tb).normalized();  // the path turns counter-clockwise about it
      const Vec3 in = a.to - d * ta, out = b.from + d * tb;
      PathSegment arc = arc_segment(in, in + r * axis.cross(ta), axis, turn);
      arc.to = out;
      blend[i] = arc;
      trim_end[i] = trim_start[i + 1] = d;
      c.radius_m = r;
      c.length_m = r * turn;
      c.deviation_m = r * (1 / std::cos(half) - 1);
      c.status = "blended";
    }
    if (report) report->push_back(c);
  }
  std::vector<PathSegment> out;
  for (std::size_t i = 0; i < n; ++i) {
    PathSegment p = pieces[i];
    if (!p.arc) {
      const Vec3 t = p.tangent(0);
      const double keep = p.length_m() - trim_start[i] - trim_end[i];
      p.from += trim_start[i] * t;
      p.to -= trim_end[i] * t;
      if (keep > 1e-12) out.push_back(p);  // a piece both blends took whole is gone
    } else {
      out.push_back(p);
    }
    if (blend[i]) out.push_back(*blend[i]);
  }
  return out;
}

}  // namespace urtrace
