#include "urtrace/path/contour.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "urtrace/error.hpp"

namespace urtrace {
namespace {

double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

// index of the segment holding arc length s
std::size_t segment_at(const std::vector<double>& cumulative, double s) {
  const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), s);
  const std::size_t i = it == cumulative.begin() ? 0 : std::size_t(it - cumulative.begin()) - 1;
  return std::min(i, cumulative.size() - 2);
}

}  // namespace

const char* to_string(ContourType type) {
  switch (type) {
    case ContourType::Line:
      return "line";
    case ContourType::Circle:
      return "circle";
    case ContourType::Polyline:
      return "polyline";
    case ContourType::Path:
      return "path";
  }
  return "unknown";
}

// ---- path pieces ------------------------------------------------------------------------------

namespace {

// the arc's in-plane axes: u from the centre towards its start, v = normal × u
void arc_axes(const PathSegment& a, Vec3& u, Vec3& v) {
  u = (a.from - a.center).normalized();
  v = a.normal.cross(u);
}

// a clothoid's heading at σ: the angle turned from start_dir about the normal
double spiral_heading(const PathSegment& g, double sigma) {
  return g.kappa0 * sigma + 0.5 * g.kappa_rate * sigma * sigma;
}

Vec3 spiral_direction(const PathSegment& g, double sigma) {
  const double phi = spiral_heading(g, sigma);
  return std::cos(phi) * g.start_dir + std::sin(phi) * g.normal.cross(g.start_dir);
}

// ∫ from a to b of the clothoid's direction: five-point Gauss–Legendre on pieces short enough
// that each turns by at most 1/8 rad (the integrand is then resolved to round-off)
Vec3 spiral_integral(const PathSegment& g, double a, double b) {
  static constexpr double x[] = {0.0, 0.5384693101056831, 0.9061798459386640};
  static constexpr double w[] = {0.5688888888888889, 0.4786286704993665, 0.2369268850561891};
  const double top = g.kappa0 + std::abs(g.kappa_rate) * g.spiral_length_m;
  const int m = std::max(1, static_cast<int>(std::ceil(std::abs(b - a) * top * 8)));
  Vec3 sum = Vec3::Zero();
  const double h = (b - a) / m;
  for (int i = 0; i < m; ++i) {
    const double mid = a + (i + 0.5) * h;
    sum += w[0] * spiral_direction(g, mid);
    for (int k = 1; k < 3; ++k)
      sum += w[k] *
             (spiral_direction(g, mid - x[k] * h / 2) + spiral_direction(g, mid + x[k] * h / 2));
  }
  return sum * (h / 2);
}

}  // namespace

double PathSegment::length_m() const {
  if (spiral) return spiral_length_m;
  return arc ? radius_m * std::abs(sweep_rad) : (to - from).norm();
}

Vec3 PathSegment::curvature(double f) const {
  f = std::clamp(f, 0.0, 1.0);
  if (spiral) {
    const double sigma = f * spiral_length_m;
    return (kappa0 + kappa_rate * sigma) * normal.cross(spiral_direction(*this, sigma));
  }
  if (!arc) return Vec3::Zero();
  return (center - point(f)) / (radius_m * radius_m);
}

Vec3 PathSegment::point(double f) const {
  f = std::clamp(f, 0.0, 1.0);
  if (spiral) return f >= 1 ? to : Vec3(from + spiral_integral(*this, 0, f * spiral_length_m));
  if (!arc) return from + f * (to - from);
  if (f >= 1) return to;
  Vec3 u, v;
  arc_axes(*this, u, v);
  const double a = f * sweep_rad;
  return center + radius_m * (std::cos(a) * u + std::sin(a) * v);
}

Vec3 PathSegment::tangent(double f) const {
  if (spiral) return spiral_direction(*this, std::clamp(f, 0.0, 1.0) * spiral_length_m);
  if (!arc) return (to - from).normalized();
  Vec3 u, v;
  arc_axes(*this, u, v);
  const double a = std::clamp(f, 0.0, 1.0) * sweep_rad;
  return (sweep_rad >= 0 ? 1.0 : -1.0) * (-std::sin(a) * u + std::cos(a) * v);
}

double PathSegment::distance(const Vec3& p) const {
  if (spiral) {
    // the nearest of 16 samples (each a short quadrature from the last), then Newton on
    // g(σ) = (c(σ) − p)·t(σ), g' = 1 + (c(σ) − p)·κ(σ)
    constexpr int kSamples = 16;
    const double h = spiral_length_m / kSamples;
    Vec3 c = from;
    double best = (p - c).norm(), at = 0;
    for (int i = 1; i <= kSamples; ++i) {
      c += spiral_integral(*this, (i - 1) * h, i * h);
      if ((p - c).norm() < best) best = (p - c).norm(), at = i * h;
    }
    double sigma = at;
    Vec3 q = point(sigma / spiral_length_m);
    for (int it = 0; it < 8; ++it) {
      const Vec3 t = spiral_direction(*this, sigma);
      const double g = (q - p).dot(t);
      const double dg = 1 + (q - p).dot(curvature(sigma / spiral_length_m));
      if (!(dg > 1e-12)) break;
      const double next = std::clamp(sigma - g / dg, 0.0, spiral_length_m);
      q += spiral_integral(*this, sigma, next);
      const bool done = std::abs(next - sigma) < 1e-15;
      sigma = next;
      if (done) break;
    }
    return std::min(best, (p - q).norm());
  }
  if (!arc) return segment_distance(p, from, to);
  // the closest point of the circle is at p's angle about the centre: on the arc if that angle
  // lies within the sweep, else the nearer end
  Vec3 u, v;
  arc_axes(*this, u, v);
  const Vec3 q = p - center;
  const double h = q.dot(normal);
  const Vec3 w = q - h * normal;
  const double rho = w.norm();
  if (rho < 1e-15) return std::hypot(radius_m, h);
  double a = std::atan2(w.dot(v), w.dot(u));  // (-π, π], counter-clockwise about the normal
  const double sweep = std::abs(sweep_rad);
  if (sweep_rad < 0) a = -a;             // measured the way the arc turns
  if (a < 0) a += 2 * std::numbers::pi;  // [0, 2π)
  if (a <= sweep + 1e-15) return std::hypot(rho - radius_m, h);
  return std::min((p - from).norm(), (p - to).norm());
}

PathSegment line_segment(const Vec3& from, const Vec3& to) {
  PathSegment s;
  s.from = from, s.to = to;
  return s;
}

PathSegment arc_segment(const Vec3& from, const Vec3& center, const Vec3& normal,
                        double sweep_rad) {
  PathSegment s;
  s.arc = true;
  s.from = from, s.center = center, s.normal = normal.normalized(), s.sweep_rad = sweep_rad;
  const Vec3 r = from - center;
  s.radius_m = (r - r.dot(s.normal) * s.normal).norm();
  Vec3 u, v;
  arc_axes(s, u, v);
  s.to = center + s.radius_m * (std::cos(sweep_rad) * u + std::sin(sweep_rad) * v);
  return s;
}

PathSegment spiral_segment(const Vec3& from, const Vec3& start_dir, const Vec3& normal,
                           double kappa0, double kappa_rate, double length_m) {
  PathSegment s;
  s.spiral = true;
  s.from = from;
  s.normal = normal.normalized();
  s.start_dir = (start_dir - start_dir.dot(s.normal) * s.normal).normalized();
  s.kappa0 = kappa0, s.kappa_rate = kappa_rate, s.spiral_length_m = length_m;
  s.to = from + spiral_integral(s, 0, length_m);
  s.center = from + spiral_integral(s, 0, length_m / 2);
  return s;
}

Contour make_path(const std::vector<PathSegment>& segments) {
  if (segments.empty()) throw_bad_input("contour: a path needs at least one piece");
  Contour c;
  c.type_ = ContourType::Path;
  c.segments_ = segments;
  c.cumulative_.push_back(0);
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const PathSegment& g = segments[i];
    const double len = g.length_m();
    if (!(len > 1e-9) || !std::isfinite(len))
      throw_bad_input("contour: piece " + std::to_string(i + 1) +
                      " of the path has no length (a segment needs a positive length)");
    if (g.spiral && !(g.kappa0 >= 0 && g.kappa0 + g.kappa_rate * g.spiral_length_m >= -1e-12 &&
                      std::isfinite(g.kappa0 + g.kappa_rate)))
      throw_bad_input("contour: clothoid " + std::to_string(i + 1) +
                      " of the path has a negative curvature");
    if (g.arc && !(g.radius_m > 1e-9))
      throw_bad_input("contour: arc " + std::to_string(i + 1) + " of the path has no radius");
    if (i > 0 && (g.from - segments[i - 1].to).norm() > 1e-6)
      throw_bad_input("contour: piece " + std::to_string(i + 1) + " of the path starts " +
                      std::to_string((g.from - segments[i - 1].to).norm() * 1e3) +
                      " mm away from where piece " + std::to_string(i) + " ends");
    c.cumulative_.push_back(c.cumulative_.back() + len);
  }
  c.length_m_ = c.cumulative_.back();
  c.points_ = {segments.front().from, segments.back().to};
  // boxes: a line's ends; an arc's full circle (centre ± r); a clothoid's middle ± half its
  // length (every point of it lies within that of its middle)
  for (const PathSegment& g : segments) {
    Contour::Box b;
    if (g.spiral) {
      b = {(g.center.array() - g.spiral_length_m / 2).matrix(),
           (g.center.array() + g.spiral_length_m / 2).matrix()};
    } else if (g.arc) {
      // its ends, and the points of its circle farthest along each axis that lie on it
      b = {g.from.cwiseMin(g.to), g.from.cwiseMax(g.to)};
      for (int k = 0; k < 3; ++k) {
        const Vec3 axis = Vec3::Unit(k) - g.normal[k] * g.normal;
        if (!(axis.norm() > 1e-12)) continue;
        for (const double side : {-1.0, 1.0}) {
          const Vec3 q = g.center + side * g.radius_m * axis.normalized();
          if (g.distance(q) < 1e-12) b.lo = b.lo.cwiseMin(q), b.hi = b.hi.cwiseMax(q);
        }
      }
    } else {
      b = {g.from.cwiseMin(g.to), g.from.cwiseMax(g.to)};
    }
    c.piece_box_.push_back(b);
  }
  constexpr std::size_t kChunk = 32;
  for (std::size_t first = 0; first < segments.size(); first += kChunk) {
    const std::size_t last = std::min(first + kChunk, segments.size()) - 1;
    Contour::Box b = c.piece_box_[first];
    for (std::size_t i = first + 1; i <= last; ++i)
      b.lo = b.lo.cwiseMin(c.piece_box_[i].lo), b.hi = b.hi.cwiseMax(c.piece_box_[i].hi);
    c.chunks_.push_back({b, first, last});
  }
  return c;
}

Vec3 Contour::point_at(double s) const {
  s = std::clamp(s, 0.0, length_m_);
  if (type_ == ContourType::Path) {
    const std::size_t i = segment_at(cumulative_, s);
    return segments_[i].point((s - cumulative_[i]) / (cumulative_[i + 1] - cumulative_[i]));
  }
  if (type_ == ContourType::Circle) {
    const double a = start_angle_ + direction_ * s / radius_m_;
    return center_ + radius_m_ * (std::cos(a) * u_ + std::sin(a) * v_);
  }
  const std::size_t i = segment_at(cumulative_, s);
  const double len = cumulative_[i + 1] - cumulative_[i];
  return points_[i] + (s - cumulative_[i]) / len * (points_[i + 1] - points_[i]);
}

Vec3 Contour::tangent_at(double s) const {
  s = std::clamp(s, 0.0, length_m_);
  if (type_ == ContourType::Path) {
    const std::size_t i = segment_at(cumulative_, s);
    return segments_[i].tangent((s - cumulative_[i]) / (cumulative_[i + 1] - cumulative_[i]));
  }
  if (type_ == ContourType::Circle) {
    const double a = start_angle_ + direction_ * s / radius_m_;
    return direction_ * (-std::sin(a) * u_ + std::cos(a) * v_);
  }
  const std::size_t i = segment_at(cumulative_, s);
  return (points_[i + 1] - points_[i]).normalized();
}

Vec3 Contour::curvature_at(double s) const {
  s = std::clamp(s, 0.0, length_m_);
  if (type_ == ContourType::Circle) return (center_ - point_at(s)) / (radius_m_ * radius_m_);
  if (type_ != ContourType::Path) return Vec3::Zero();
  const std::size_t i = segment_at(cumulative_, s);
  return segments_[i].curvature((s - cumulative_[i]) / (cumulative_[i + 1] - cumulative_[i]));
}

std::vector<double> Contour::breaks_m() const {
  if (type_ == ContourType::Path || type_ == ContourType::Polyline) return cumulative_;
  return {0.0, length_m_};
}

double Contour::Box::distance(const Vec3& p) const {
  return (lo - p).cwiseMax(p - hi).cwiseMax(0.0).norm();
}

double Contour::distance(const Vec3& p) const {
  if (type_ == ContourType::Circle) {
    const Vec3 r = p - center_;
    const double h = r.dot(normal_);
    const double rho = (r - h * normal_).norm();
    return std::hypot(rho - radius_m_, h);
  }
  double best = INFINITY;
  if (type_ == ContourType::Path) {
    // the runs nearest first; within one, a piece only where its sphere can be nearer
    std::vector<std::pair<double, std::size_t>> order;
    order.reserve(chunks_.size());
    for (std::size_t i = 0; i < chunks_.size(); ++i)
      order.emplace_back(chunks_[i].box.distance(p), i);
    std::sort(order.begin(), order.end());
    for (const auto& [bound, i] : order) {
      if (bound >= best) break;
      for (std::size_t k = chunks_[i].first; k <= chunks_[i].last; ++k)
        if (piece_box_[k].distance(p) < best) best = std::min(best, segments_[k].distance(p));
    }
    return best;
  }
  for (std::size_t i = 0; i + 1 < points_.size(); ++i)
    best = std::min(best, segment_distance(p, points_[i], points_[i + 1]));
  return best;
}

Contour make_polyline(const std::vector<Vec3>& points) {
  if (points.size() < 2)
    throw_bad_input("contour: a polyline needs at least 2 points, got " +
                    std::to_string(points.size()));
  Contour c;
  c.type_ = ContourType::Polyline;
  c.points_ = points;
  c.cumulative_.push_back(0);
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const double len = (points[i + 1] - points[i]).norm();
    if (!(len > 1e-9))
      throw_bad_input("contour: points " + std::to_string(i + 1) + " and " + std::to_string(i + 2) +
                      " coincide (a segment needs a positive length)");
    c.cumulative_.push_back(c.cumulative_.back() + len);
  }
  c.length_m_ = c.cumulative_.back();
  return c;
}

Contour make_line(const Vec3& from, const Vec3& to) {
  if (!((to - from).norm() > 1e-9))
    throw_bad_input("contour: the line's start and end coincide (length must be positive)");
  Contour c = make_polyline({from, to});
  c.type_ = ContourType::Line;
  return c;
}

Contour make_circle(const Vec3& center, double radius_m, const Vec3& normal, double start_angle_rad,
                    bool ccw) {
  if (!(radius_m > 0) || !std::isfinite(radius_m))
    throw_bad_input("contour: radius_m must be positive, got " + std::to_string(radius_m));
  if (!(normal.norm() > 1e-9))
    throw_bad_input("contour: the circle's normal must be a non-zero vector");
  Contour c;
  c.type_ = ContourType::Circle;
  c.center_ = center;
  c.radius_m_ = radius_m;
  c.normal_ = normal.normalized();
  // first in-plane axis: base x projected into the plane (base y if the normal is along x)
  const Vec3 ref = std::abs(c.normal_.x()) > 0.9 ? Vec3::UnitY() : Vec3::UnitX();
  c.u_ = (ref - ref.dot(c.normal_) * c.normal_).normalized();
  c.v_ = c.normal_.cross(c.u_);
  c.start_angle_ = start_angle_rad;
  c.direction_ = ccw ? 1 : -1;
  c.length_m_ = 2 * std::numbers::pi * radius_m;
  return c;
}

}  // namespace urtrace
