#include "urtrace/plan/random_scenes.hpp"

#include <cmath>
#include <cstring>
#include <numbers>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "urtrace/plan/potential_field.hpp"

namespace urtrace {
namespace {

bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * std::size_t(a.size())) == 0;
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

bool identical(const ArmScene& a, const ArmScene& b) {
  if (!same_bits(a.q_start, b.q_start) || !same_bits(a.q_goal, b.q_goal)) return false;
  if (a.obstacles.size() != b.obstacles.size()) return false;
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    const Obstacle &x = a.obstacles[i], &y = b.obstacles[i];
    if (x.name != y.name || x.type != y.type || !same_bits(x.center_m, y.center_m) ||
        !same_bits(x.radius_m, y.radius_m) || !same_bits(x.from_m, y.from_m) ||
        !same_bits(x.to_m, y.to_m) || !same_bits(x.half_extents_m, y.half_extents_m) ||
        !same_bits(x.rotation, y.rotation))
      return false;
  }
  return true;
}

const RobotModel& ur5() {
  return robot_model("ur5");
}

TEST(RandomArmScenes, OneSeedGivesIdenticalScenesBitForBit) {
  const auto a = random_arm_scenes(ur5(), 2026, 40);
  const auto b = random_arm_scenes(ur5(), 2026, 40);
  ASSERT_EQ(a.size(), 40u);
  ASSERT_EQ(b.size(), 40u);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(identical(a[i], b[i])) << "scene " << i;
  // fewer scenes are the first ones of more: a scene never depends on how many follow
  const auto prefix = random_arm_scenes(ur5(), 2026, 7);
  for (std::size_t i = 0; i < prefix.size(); ++i)
    EXPECT_TRUE(identical(prefix[i], a[i])) << "scene " << i;
}

TEST(RandomArmScenes, DifferentSeedsGiveDifferentScenes) {
  std::vector<std::vector<ArmScene>> runs;
  for (std::uint64_t seed = 1; seed <= 20; ++seed)
    runs.push_back(random_arm_scenes(ur5(), seed, 5));
  for (std::size_t s = 0; s < runs.size(); ++s)
    for (std::size_t t = s + 1; t < runs.size(); ++t)
      for (std::size_t i = 0; i < 5; ++i) {
        EXPECT_FALSE(same_bits(runs[s][i].q_start, runs[t][i].q_start))
            << "seeds " << s + 1 << " and " << t + 1 << ", scene " << i;
        EXPECT_FALSE(identical(runs[s][i], runs[t][i]));
      }
}

TEST(RandomArmScenes, TheFirstSceneStartsAtTheSeedsFirstPortableDraws) {
  // the generator draws 53-bit uniforms from mt19937_64's raw output, whose sequence the C++
  // standard fixes: a scene's start tool position is (r cos a, r sin a, z) from three consecutive
  // draws. Seed 6's first candidate scene is accepted (most seeds have their first
  // candidate redrawn), so its first scene starts at the seed's first three draws
  const std::uint64_t seed = 6;
  std::mt19937_64 e(seed);
  auto u = [&] { return double(e() >> 11) * 0x1.0p-53; };
  const double r = 0.3 + 0.4 * u(), a = 2 * std::numbers::pi * u(), z = 0.1 + 0.4 * u();
  const ArmScene sc = random_arm_scenes(ur5(), seed, 1).at(0);
  const Vec3 p = forward_kinematics(ur5(), sc.q_start).p;
  EXPECT_LT((p - Vec3(r * std::cos(a), r * std::sin(a), z)).norm(), 1e-12);
}

TEST(RandomArmScenes, StartAndGoalKeepTheGeneratorsClearance) {
  // the header promises configurations that do not touch an obstacle; the generator redraws any
  // scene whose start or goal is closer than 30 mm, above the planner's 20 mm margin, so that a
  // plan's smallest clearance is decided by the path, not by its ends
  int scenes = 0;
  double closest = INFINITY;
  for (std::uint64_t seed : {2026u, 1u, 2u, 3u}) {
    for (const ArmScene& sc : random_arm_scenes(ur5(), seed, 50)) {
      ++scenes;
      for (const Joints& q : {sc.q_start, sc.q_goal}) {
        const double c = arm_clearance(ur5(), q, sc.obstacles);
        EXPECT_GE(c, 0.03) << "seed " << seed << " scene " << scenes;
        closest = std::min(closest, c);
      }
    }
  }
  EXPECT_EQ(scenes, 200);
  EXPECT_LT(closest, 0.04);  // the bound is approached: the redraw rule is what keeps it
}

TEST(RandomArmScenes, ScenesAreWhatTheHeaderDescribes) {
  const RobotModel& robot = ur5();
  const Mat3 down = rotation_from_rpy(Vec3(std::numbers::pi, 0, 0));
  std::set<ObstacleType> kinds;
  std::set<std::size_t> counts;
  for (const ArmScene& sc : random_arm_scenes(robot, 2026, 100)) {
    Vec3 ends[2];
    for (int k = 0; k < 2; ++k) {
      const Joints& q = k == 0 ? sc.q_start : sc.q_goal;
      const Pose f = forward_kinematics(robot, q);
      ends[k] = f.p;
      // 0.3-0.7 m from the base axis, 0.1-0.5 m high, tool pointing down
      const double radius = std::hypot(f.p.x(), f.p.y());
      EXPECT_GE(radius, 0.3 - 1e-9);
      EXPECT_LE(radius, 0.7 + 1e-9);
      EXPECT_GE(f.p.z(), 0.1 - 1e-9);
      EXPECT_LE(f.p.z(), 0.5 + 1e-9);
      EXPECT_LT((f.R - down).norm(), 1e-9);
      // inside the limits, on the elbow-up branch: the IK solution that is q says so
      for (int j = 0; j < 6; ++j) {
        EXPECT_GE(q[j], robot.q_min[j]);
        EXPECT_LE(q[j], robot.q_max[j]);
      }
      IkOptions o;
      o.seed = q;
      const IkResult ik = inverse_kinematics(robot, f, o);
      ASSERT_GT(ik.count, 0);
      const IkSolution& s = ik.solutions[0];  // sorted by distance to the seed
      ASSERT_LT(s.distance, 1e-9);
      EXPECT_TRUE(s.branch.elbow_up) << s.branch.label();
    }
    // one to three valid obstacles around the segment between the two tool positions
    counts.insert(sc.obstacles.size());
    EXPECT_GE(sc.obstacles.size(), 1u);
    EXPECT_LE(sc.obstacles.size(), 3u);
    for (const Obstacle& o : sc.obstacles) {
      EXPECT_NO_THROW(o.validate()) << o.name;
      kinds.insert(o.type);
      const Vec3 c = o.type == ObstacleType::Capsule ? Vec3((o.from_m + o.to_m) / 2) : o.center_m;
      const Vec3 ab = ends[1] - ends[0];
      const double t = std::clamp((c - ends[0]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      // the centre is drawn within ±0.15 m across and 0-0.12 m above a point of the segment
      EXPECT_LE((c - (ends[0] + t * ab)).norm(), 0.25) << o.name;
    }
  }
  EXPECT_EQ(kinds.size(), 3u);   // spheres, capsules and boxes all occur
  EXPECT_EQ(counts.size(), 3u);  // and one, two and three obstacles
}

}  // namespace
}  // namespace urtrace
