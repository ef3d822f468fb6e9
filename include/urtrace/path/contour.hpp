#pragma once
// Contours the tool follows (line, circle, polyline, and a path of lines and circular arcs, which a
// G-code program gives), parameterised by arc length, with the exact closest-point distance used
// as the contour error (reference/methods.md §3.3).

#include <vector>

#include "urtrace/types.hpp"

namespace urtrace {

enum class ContourType { Line, Circle, Polyline, Path };
const char* to_string(ContourType type);

/// One piece of a path: a straight segment from `from` to `to`, or a circular arc about `center`
/// of radius `radius_m` in the plane of unit `normal`, starting at `from` and turning by
/// `sweep_rad` about the normal (positive: counter-clockwise seen from the normal's tip; ±2π a
/// full circle), ending at `to`.
///
/// Or a clothoid (`spiral`): from `from` in the unit direction `start_dir`, turning
/// counter-clockwise about `normal` with a curvature that changes linearly along it,
/// κ(σ) = kappa0 + kappa_rate·σ ≥ 0 over its length `spiral_length_m` (Euler's spiral; its points
/// are the Fresnel integrals, computed by Gauss–Legendre quadrature to round-off); its `center`
/// holds its middle point.
struct PathSegment {
  bool arc = false;
  bool spiral = false;
  Vec3 from = Vec3::Zero(), to = Vec3::Zero();
  Vec3 center = Vec3::Zero(), normal = Vec3::UnitZ();
  double radius_m = 0, sweep_rad = 0;
  Vec3 start_dir = Vec3::UnitX();
  double kappa0 = 0, kappa_rate = 0, spiral_length_m = 0;
  double length_m() const;
  Vec3 point(double u) const;            ///< at fraction u ∈ [0, 1] of its length
  Vec3 tangent(double u) const;          ///< unit direction of travel there
  Vec3 curvature(double u) const;        ///< d(tangent)/d(arc length) there [1/m]
  double distance(const Vec3& p) const;  ///< distance from p to the piece (a clothoid's by
                                         ///< Newton's method from the nearest of 16 samples)
};

/// A straight piece.
PathSegment line_segment(const Vec3& from, const Vec3& to);
/// An arc from `from` about `center` in the plane of `normal`, turning by `sweep_rad` (its end is
/// computed); `from` must lie off the centre in that plane.
PathSegment arc_segment(const Vec3& from, const Vec3& center, const Vec3& normal, double sweep_rad);

/// An immutable contour in the robot's base frame [m]; build it with make_line(), make_circle()
/// or make_polyline(), which validate their input.
class Contour {
 public:
  ContourType type() const { return type_; }
  double length_m() const { return length_m_; }
  /// Point at arc length s ∈ [0, length] (clamped).
  Vec3 point_at(double s) const;
  /// Unit tangent d(point)/ds at arc length s (the incoming segment's at a polyline vertex).
  Vec3 tangent_at(double s) const;
  /// d(tangent)/ds at arc length s [1/m]: zero on straight pieces, (centre − point)/r² on arcs
  /// and circles (a path's vertex takes the piece that starts there).
  Vec3 curvature_at(double s) const;
  /// The arc lengths where its pieces meet, from 0 to length_m() (a line or circle: both ends);
  /// the curvature is smooth between two of them.
  std::vector<double> breaks_m() const;
  /// Exact distance from p to the contour [m]: to the segment(s) for lines and polylines,
  /// sqrt((ρ − R)² + h²) for the (closed) circle; a path's nearest piece, its pieces visited
  /// nearest run first and skipped where a bounding box is farther than the nearest so far.
  double distance(const Vec3& p) const;
  const std::vector<Vec3>& points() const { return points_; }
  const Vec3& center() const { return center_; }
  double radius_m() const { return radius_m_; }
  const Vec3& normal() const { return normal_; }

  friend Contour make_line(const Vec3&, const Vec3&);
  friend Contour make_circle(const Vec3&, double, const Vec3&, double, bool);
  friend Contour make_polyline(const std::vector<Vec3>&);
  friend Contour make_path(const std::vector<PathSegment>&);
  const std::vector<PathSegment>& segments() const { return segments_; }  ///< a path's pieces

 private:
  ContourType type_ = ContourType::Line;
  std::vector<Vec3> points_;        // line and polyline vertices
  std::vector<double> cumulative_;  // arc length at each vertex (a path's: at each piece's start)
  std::vector<PathSegment> segments_;
  // a path's pieces in runs of 32, each piece and each run inside an axis-aligned box:
  // distance() visits the runs nearest first and stops at the first whose box is farther than the
  // nearest piece found, and within a run skips the pieces whose box is
  struct Box {
    Vec3 lo, hi;
    double distance(const Vec3& p) const;  // 0 inside
  };
  struct Chunk {
    Box box;
    std::size_t first, last;
  };
  std::vector<Chunk> chunks_;
  std::vector<Box> piece_box_;
  Vec3 center_ = Vec3::Zero(), normal_ = Vec3::UnitZ(), u_ = Vec3::UnitX(), v_ = Vec3::UnitY();
  double radius_m_ = 0, start_angle_ = 0, direction_ = 1, length_m_ = 0;
};

/// Straight segment from `from` to `to`; throws Error(BadInput) if they coincide.
Contour make_line(const Vec3& from, const Vec3& to);

/// One full turn of the circle of centre `center`, radius `radius_m` > 0, in the plane of unit
/// `normal`, starting at `start_angle_rad` (measured from the plane's first axis: the projection
/// of the base x axis, or of y if the normal is along x), counter-clockwise about the normal if
/// `ccw`.
Contour make_circle(const Vec3& center, double radius_m, const Vec3& normal, double start_angle_rad,
                    bool ccw);

/// Polyline through `points` (at least two, consecutive ones distinct); corners are passed at
/// speed, since one timing law spans the whole length.
Contour make_polyline(const std::vector<Vec3>& points);

/// A clothoid from `from` along unit `start_dir`, turning about `normal` with curvature
/// kappa0 + kappa_rate·σ (never negative) over `length_m` (its end is computed).
PathSegment spiral_segment(const Vec3& from, const Vec3& start_dir, const Vec3& normal,
                           double kappa0, double kappa_rate, double length_m);

/// A path through `segments` (at least one, each of positive length, each starting within 1 µm
/// of where the previous one ends); throws Error(BadInput) naming the piece otherwise.
Contour make_path(const std::vector<PathSegment>& segments);

}  // namespace urtrace
