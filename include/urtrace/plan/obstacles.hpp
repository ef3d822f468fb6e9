#pragma once
// Obstacles (sphere, capsule, box) and exact distances to points and segments: the geometry the
// potential fields and the clearance checks stand on.

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "urtrace/types.hpp"

namespace urtrace {

enum class ObstacleType { Sphere, Capsule, Box };
const char* to_string(ObstacleType type);

/// An obstacle in the robot's base frame [m]. A sphere is centre + radius (a circle of the planar
/// scene is a sphere centred in the plane); a capsule is a segment from-to + radius; a box is a
/// centre, half extents and a rotation.
struct Obstacle {
  std::string name;
  ObstacleType type = ObstacleType::Sphere;
  Vec3 center_m = Vec3::Zero();
  double radius_m = 0;
  Vec3 from_m = Vec3::Zero(), to_m = Vec3::Zero();
  Vec3 half_extents_m = Vec3::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();

  /// Throws Error(BadInput) naming the obstacle if a size is not positive and finite.
  void validate() const;
};

/// {name, type} and the type's own fields: a sphere's center_m and radius_m, a capsule's from_m,
/// to_m and radius_m, a box's center_m, half_extents_m and rotation (rows, box to base frame).
void to_json(nlohmann::json& j, const Obstacle& obstacle);

/// Signed distance [m] from p to the obstacle's surface (negative inside) and the unit direction
/// in which it grows fastest (away from the obstacle).
struct Distance {
  double d = 0;
  Vec3 direction = Vec3::UnitX();
};
Distance distance_to(const Obstacle& obstacle, const Vec3& p);

/// Signed distance from the segment a-b to the obstacle, with the segment's closest point.
struct SegmentDistance {
  double d = 0;
  Vec3 point = Vec3::Zero();       ///< the closest point on the segment
  Vec3 direction = Vec3::UnitX();  ///< away from the obstacle, at that point
};
SegmentDistance distance_to_segment(const Obstacle& obstacle, const Vec3& a, const Vec3& b);

}  // namespace urtrace
