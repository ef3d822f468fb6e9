#include "urtrace/plan/obstacles.hpp"

#include <algorithm>
#include <cmath>

#include "urtrace/error.hpp"
#include "urtrace/io/json.hpp"

namespace urtrace {
namespace {

Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 < 1e-300) return a;
  return a + std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) * ab;
}

// closest points of two segments (Ericson, Real-Time Collision Detection §5.1.9, as math)
void closest_segments(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2, Vec3& c1,
                      Vec3& c2) {
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a < 1e-300 && e < 1e-300) {
    c1 = p1, c2 = p2;
    return;
  }
  if (a < 1e-300) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e < 1e-300) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 1e-300 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0)
        t = 0, s = std::clamp(-c / a, 0.0, 1.0);
      else if (t > 1)
        t = 1, s = std::clamp((b - c) / a, 0.0, 1.0);
    }
  }
  c1 = p1 + s * d1;
  c2 = p2 + t * d2;
}

Vec3 unit_or(const Vec3& v, const Vec3& fallback) {
  const double n = v.norm();
  return n > 1e-15 ? Vec3(v / n) : fallback;
}

Distance box_distance(const Obstacle& o, const Vec3& p) {
  const Vec3 local = o.rotation.transpose() * (p - o.center_m);
  const Vec3 h = o.half_extents_m;
  const Vec3 q = local.cwiseAbs() - h;
  Distance out;
  if ((q.array() > 0).any()) {
    const Vec3 outside = q.cwiseMax(0.0);
    out.d = outside.norm();
    Vec3 g = outside.cwiseProduct(local.cwiseSign());
    out.direction = o.rotation * unit_or(g, Vec3::UnitX());
  } else {
    // inside: the nearest face
    Eigen::Index axis;
    out.d = q.maxCoeff(&axis);
    Vec3 g = Vec3::Zero();
    g[axis] = local[axis] >= 0 ? 1 : -1;
    out.direction = o.rotation * g;
  }
  return out;
}

}  // namespace

const char* to_string(ObstacleType type) {
  switch (type) {
    case ObstacleType::Sphere:
      return "sphere";
    case ObstacleType::Capsule:
      return "capsule";
    case ObstacleType::Box:
      return "box";
  }
  return "unknown";
}

void Obstacle::validate() const {
  const std::string who = "obstacle '" + name + "'";
  if (type == ObstacleType::Box) {
    for (int i = 0; i < 3; ++i)
      if (!(half_extents_m[i] > 0) || !std::isfinite(half_extents_m[i]))
        throw_bad_input(who + ": half_extents_m must be positive, got " +
                        std::to_string(half_extents_m[i]));
    return;
  }
  if (!(radius_m > 0) || !std::isfinite(radius_m))
    throw_bad_input(who + ": radius_m must be positive, got " + std::to_string(radius_m));
}

Distance distance_to(const Obstacle& o, const Vec3& p) {
  switch (o.type) {
    case ObstacleType::Sphere: {
      const Vec3 r = p - o.center_m;
      return {r.norm() - o.radius_m, unit_or(r, Vec3::UnitX())};
    }
    case ObstacleType::Capsule: {
      const Vec3 r = p - closest_on_segment(p, o.from_m, o.to_m);
      return {r.norm() - o.radius_m, unit_or(r, Vec3::UnitX())};
    }
    case ObstacleType::Box:
      return box_distance(o, p);
  }
  return {};
}

SegmentDistance distance_to_segment(const Obstacle& o, const Vec3& a, const Vec3& b) {
  SegmentDistance out;
  if (o.type == ObstacleType::Sphere || o.type == ObstacleType::Capsule) {
    Vec3 on_seg, on_obstacle;
    if (o.type == ObstacleType::Sphere) {
      on_seg = closest_on_segment(o.center_m, a, b);
      on_obstacle = o.center_m;
    } else {
      closest_segments(a, b, o.from_m, o.to_m, on_seg, on_obstacle);
    }
    const Vec3 r = on_seg - on_obstacle;
    out.d = r.norm() - o.radius_m;
    out.point = on_seg;
    out.direction = unit_or(r, Vec3::UnitX());
    return out;
  }
  // box: the distance along the segment is convex; golden-section search on its parameter
  auto at = [&](double t) { return box_distance(o, a + t * (b - a)).d; };
  double lo = 0, hi = 1;
  const double g = (std::sqrt(5.0) - 1) / 2;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo), f1 = at(x1), f2 = at(x2);
  for (int i = 0; i < 80 && hi - lo > 1e-12; ++i) {
    if (f1 < f2)
      hi = x2, x2 = x1, f2 = f1, x1 = hi - g * (hi - lo), f1 = at(x1);
    else
      lo = x1, x1 = x2, f1 = f2, x2 = lo + g * (hi - lo), f2 = at(x2);
  }
  double t = (lo + hi) / 2;
  for (double end : {0.0, 1.0})
    if (at(end) < at(t)) t = end;
  out.point = a + t * (b - a);
  const Distance d = box_distance(o, out.point);
  out.d = d.d;
  out.direction = d.direction;
  return out;
}

void to_json(nlohmann::json& j, const Obstacle& o) {
  j = {{"name", o.name}, {"type", to_string(o.type)}};
  if (o.type == ObstacleType::Capsule) {
    j["from_m"] = json_array(o.from_m), j["to_m"] = json_array(o.to_m), j["radius_m"] = o.radius_m;
  } else if (o.type == ObstacleType::Box) {
    j["center_m"] = json_array(o.center_m), j["half_extents_m"] = json_array(o.half_extents_m);
    nlohmann::json rows = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) rows.push_back(json_array(o.rotation.row(r).transpose()));
    j["rotation"] = rows;  // row-major, box frame to base frame
  } else {
    j["center_m"] = json_array(o.center_m), j["radius_m"] = o.radius_m;
  }
}

}  // namespace urtrace
