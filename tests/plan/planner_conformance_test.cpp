// One conformance harness over every planner, as OMPL runs its planners through one set of
// cases: the point field (plan_point), the whole-arm field (plan_whole_arm) and the contour field
// in both detours (follow_contour). Each case is one scene in the tool's workspace; each planner
// maps it into its own space (a tool path, a joint path, a contour from start to goal) with the
// settings of its shipped scenario, and the same properties are asserted for all.

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <numbers>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "urtrace/plan/potential_field.hpp"

namespace urtrace {
namespace {

constexpr double kMargin = 0.02;  // every shipped [plan] scenario's margin_m

Obstacle sphere(const Vec3& c, double r, std::string name = "sphere") {
  Obstacle o;
  o.name = std::move(name), o.type = ObstacleType::Sphere, o.center_m = c, o.radius_m = r;
  return o;
}

// a scene in the tool's workspace: tool pointing down at both ends
struct Scene {
  Vec3 start{0.45, -0.2, 0.3}, goal{0.45, 0.2, 0.3};
  std::vector<Obstacle> obstacles;
};

// a planner's result with the figures only some planners have
struct Outcome {
  PlanResult plan;
  std::vector<double> extra;  // contour: deviation max and mean, equilibrium residual
};

class Planner {
 public:
  virtual ~Planner() = default;
  virtual std::string name() const = 0;
  virtual Outcome plan(const Scene& scene, unsigned long long seed) const = 0;
  /// Largest distance of the returned path from the planner's straight path (the tool segment,
  /// the joint-space segment, the contour).
  virtual double off_straight(const Scene& scene, const Outcome& out) const = 0;
  /// The path's smallest clearance recomputed here from geometry, at every sample and halfway.
  virtual double clearance(const Scene& scene, const Outcome& out) const = 0;
  /// The smaller clearance of the start and the goal.
  virtual double end_clearance(const Scene& scene) const = 0;
  /// Where an obstacle beside the straight path sits: sideways, away from the base axis (or,
  /// for a planner that detours only upwards, below the path).
  virtual Vec3 beside(const Scene& s) const {
    const Vec3 along = (s.goal - s.start).normalized(), mid = (s.start + s.goal) / 2;
    Vec3 n = Vec3(mid.x(), mid.y(), 0) - along * along.dot(Vec3(mid.x(), mid.y(), 0));
    return n.normalized();
  }
  /// A planner that draws random walks at local minima (so its seed matters there).
  virtual bool walks() const { return false; }
  /// Radius of a sphere centred on the straight path that makes the planner stall.
  virtual double trap_radius_m() const { return 0.05; }
  /// A planner that moves a sample it finds inside an obstacle out of it (the contour field's
  /// stations), instead of ending the plan as a collision.
  virtual bool leaves_obstacles() const { return false; }
};

// the smallest point clearance along a polyline, at every point and halfway between
double polyline_clearance(const std::vector<Obstacle>& obstacles, const std::vector<Vec3>& pts) {
  double c = INFINITY;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    c = std::min(c, point_clearance(obstacles, pts[i]));
    if (i + 1 < pts.size())
      c = std::min(c, point_clearance(obstacles, Vec3((pts[i] + pts[i + 1]) / 2)));
  }
  return c;
}

double segment_distance(const Vec3& a, const Vec3& b, const Vec3& p) {
  const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
  return (p - (a + t * (b - a))).norm();
}

// paper-apf's [plan]: the paper's field with Table 7's intensities and the GNRON factor
class PointPlanner final : public Planner {
 public:
  std::string name() const override { return "Point"; }
  Outcome plan(const Scene& s, unsigned long long seed) const override {
    FieldParameters f;
    f.kind = FieldKind::Paper, f.k_r = 1829, f.k_a = 4230, f.k_o = 2389;
    DescentSettings d;
    d.step_m = 0.002, d.tolerance_m = 0.004, d.max_iterations = 5000, d.margin_m = kMargin;
    d.seed = seed;
    return {plan_point(f, d, s.start, s.goal, s.obstacles), {}};
  }
  double off_straight(const Scene& s, const Outcome& o) const override {
    double worst = 0;
    for (const Vec3& p : o.plan.points)
      worst = std::max(worst, segment_distance(s.start, s.goal, p));
    return worst;
  }
  double clearance(const Scene& s, const Outcome& o) const override {
    return polyline_clearance(s.obstacles, o.plan.points);
  }
  double end_clearance(const Scene& s) const override {
    return std::min(point_clearance(s.obstacles, s.start), point_clearance(s.obstacles, s.goal));
  }
  bool walks() const override { return true; }
};

// ur5-whole-arm's [plan] as the CLI runs it (scenario/plan.cpp, whole_arm_settings): the Khatib
// field, joint-space steps of 5 × 0.002 rad, the goal within 1e-3 rad
class WholeArmPlanner final : public Planner {
 public:
  std::string name() const override { return "WholeArm"; }
  const RobotModel& robot() const { return robot_model("ur5"); }
  // the tool pose's IK solution nearest the base facing the point, elbow up (the CLI's choice)
  Joints configuration(const Vec3& p, const Joints* near) const {
    Joints home;
    home << std::atan2(p.y(), p.x()) + std::numbers::pi, -std::numbers::pi / 2,
        std::numbers::pi / 2, -std::numbers::pi / 2, -std::numbers::pi / 2, 0;
    IkOptions o;
    o.seed = near ? *near : home;
    const IkResult ik =
        inverse_kinematics(robot(), {p, rotation_from_rpy(Vec3(std::numbers::pi, 0, 0))}, o);
    EXPECT_GT(ik.count, 0);
    return ik.solutions[0].q;
  }
  void ends(const Scene& s, Joints& a, Joints& b) const {
    a = configuration(s.start, nullptr);
    b = configuration(s.goal, &a);
  }
  Outcome plan(const Scene& s, unsigned long long seed) const override {
    FieldParameters f;
    f.kind = FieldKind::Khatib, f.k_a = 1.0, f.gnron_n = 2, f.k_o = 0.002, f.influence_m = 0.12;
    JointDescentSettings d;
    d.step_rad = 0.01, d.tolerance_rad = 1e-3, d.max_iterations = 4000, d.margin_m = kMargin;
    d.seed = seed;
    Joints a, b;
    ends(s, a, b);
    return {plan_whole_arm(robot(), f, d, a, b, s.obstacles), {}};
  }
  double off_straight(const Scene& s, const Outcome& o) const override {
    Joints a, b;
    ends(s, a, b);
    double worst = 0;
    for (const Joints& q : o.plan.q) {
      const double t = std::clamp((q - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      worst = std::max(worst, (q - (a + t * (b - a))).norm());
    }
    return worst;
  }
  double clearance(const Scene& s, const Outcome& o) const override {
    double c = INFINITY;
    const auto& q = o.plan.q;
    for (std::size_t i = 0; i < q.size(); ++i) {
      c = std::min(c, arm_clearance(robot(), q[i], s.obstacles));
      if (i + 1 < q.size())
        c = std::min(c, arm_clearance(robot(), Joints((q[i] + q[i + 1]) / 2), s.obstacles));
    }
    return c;
  }
  double end_clearance(const Scene& s) const override {
    Joints a, b;
    ends(s, a, b);
    return std::min(arm_clearance(robot(), a, s.obstacles), arm_clearance(robot(), b, s.obstacles));
  }
  bool walks() const override { return true; }
  double trap_radius_m() const override { return 0.1; }
};

// paper-pdc-apf's [plan]: the Khatib field, k_a 4230, k_o 2389, range 0.08 m; the contour is
// the straight line from start to goal in 200 stations
class ContourPlanner final : public Planner {
 public:
  explicit ContourPlanner(bool lift) : lift_(lift) {}
  std::string name() const override { return lift_ ? "ContourLift" : "ContourAcross"; }
  Outcome plan(const Scene& s, unsigned long long seed) const override {
    FieldParameters f;
    f.kind = FieldKind::Khatib, f.k_a = 4230, f.k_o = 2389, f.influence_m = 0.08;
    DescentSettings d;
    d.margin_m = kMargin, d.lift_only = lift_, d.seed = seed;
    const ContourFollowResult r =
        follow_contour(f, d, make_line(s.start, s.goal), s.obstacles, 200);
    return {r.plan, {r.deviation_max_m, r.deviation_mean_m, r.equilibrium_residual_max_m}};
  }
  double off_straight(const Scene& s, const Outcome& o) const override {
    const Contour c = make_line(s.start, s.goal);
    double worst = 0;
    for (const Vec3& p : o.plan.points) worst = std::max(worst, c.distance(p));
    return worst;
  }
  double clearance(const Scene& s, const Outcome& o) const override {
    return polyline_clearance(s.obstacles, o.plan.points);
  }
  double end_clearance(const Scene& s) const override {
    return std::min(point_clearance(s.obstacles, s.start), point_clearance(s.obstacles, s.goal));
  }
  Vec3 beside(const Scene& s) const override {
    return lift_ ? Vec3(-Vec3::UnitZ()) : Planner::beside(s);  // a lift goes over: below it
  }
  bool leaves_obstacles() const override { return true; }

 private:
  bool lift_;
};

bool same_bits(const double* a, const double* b, std::size_t n) {
  return n == 0 || std::memcmp(a, b, n * sizeof(double)) == 0;  // (an empty vector's data is null)
}

bool same_path(const Outcome& a, const Outcome& b) {
  if (a.plan.points.size() != b.plan.points.size()) return false;
  for (std::size_t i = 0; i < a.plan.points.size(); ++i)
    if (!same_bits(a.plan.points[i].data(), b.plan.points[i].data(), 3)) return false;
  return true;
}

// every field of two outcomes bit for bit, but the planning time
void expect_identical(const Outcome& a, const Outcome& b) {
  const PlanResult &x = a.plan, &y = b.plan;
  EXPECT_EQ(x.status, y.status);
  EXPECT_EQ(x.detail, y.detail);
  EXPECT_EQ(x.iterations, y.iterations);
  EXPECT_EQ(x.escapes_used, y.escapes_used);
  ASSERT_EQ(x.points.size(), y.points.size());
  ASSERT_EQ(x.q.size(), y.q.size());
  ASSERT_EQ(x.clearance_m.size(), y.clearance_m.size());
  for (std::size_t i = 0; i < x.points.size(); ++i)
    ASSERT_TRUE(same_bits(x.points[i].data(), y.points[i].data(), 3)) << "point " << i;
  for (std::size_t i = 0; i < x.q.size(); ++i)
    ASSERT_TRUE(same_bits(x.q[i].data(), y.q[i].data(), 6)) << "configuration " << i;
  EXPECT_TRUE(same_bits(x.clearance_m.data(), y.clearance_m.data(), x.clearance_m.size()));
  const double fx[] = {x.length_m, x.min_clearance_m, x.final_error_m, x.turning_rad};
  const double fy[] = {y.length_m, y.min_clearance_m, y.final_error_m, y.turning_rad};
  EXPECT_TRUE(same_bits(fx, fy, 4));
  ASSERT_EQ(a.extra.size(), b.extra.size());
  EXPECT_TRUE(same_bits(a.extra.data(), b.extra.data(), a.extra.size()));
}

// every number finite; a clearance may be +inf only in a scene without obstacles
void expect_finite(const Scene& s, const Outcome& o) {
  const PlanResult& r = o.plan;
  auto clearance_ok = [&](double c) {
    return std::isfinite(c) || (s.obstacles.empty() && c == INFINITY);
  };
  ASSERT_FALSE(r.points.empty());
  for (const Vec3& p : r.points) ASSERT_TRUE(p.allFinite());
  for (const Joints& q : r.q) ASSERT_TRUE(q.allFinite());
  ASSERT_EQ(r.clearance_m.size(), r.points.size());
  for (double c : r.clearance_m) ASSERT_TRUE(clearance_ok(c)) << c;
  EXPECT_TRUE(clearance_ok(r.min_clearance_m)) << r.min_clearance_m;
  for (double v : {r.length_m, r.final_error_m, r.turning_rad, r.planning_s})
    EXPECT_TRUE(std::isfinite(v) && v >= 0) << v;
  for (double v : o.extra) EXPECT_TRUE(std::isfinite(v)) << v;
}

// one sphere of radius r beside the straight path: moved along the planner's `beside` direction
// until the path the planner takes in the free scene keeps exactly half the margin from it
Scene beside_scene(const Planner& p, double r) {
  const Scene free;
  const Outcome straight = p.plan(free, 1);
  const Vec3 mid = (free.start + free.goal) / 2, n = p.beside(free);
  double lo = 0, hi = 0.5;
  Scene s = free;
  for (int k = 0; k < 60; ++k) {
    const double at = (lo + hi) / 2;
    s.obstacles = {sphere(mid + (r + at) * n, r)};
    (p.clearance(s, straight) < kMargin / 2 ? lo : hi) = at;
  }
  s.obstacles = {sphere(mid + (r + hi) * n, r)};
  return s;
}

void PrintTo(const std::shared_ptr<const Planner>& p, std::ostream* os) {
  *os << p->name();
}

class Conformance : public ::testing::TestWithParam<std::shared_ptr<const Planner>> {
 protected:
  const Planner& planner() const { return *GetParam(); }
};

TEST_P(Conformance, AFreeSceneIsPlannedAlongTheStraightPath) {
  const Scene s;
  const Outcome o = planner().plan(s, 1);
  expect_finite(s, o);
  EXPECT_EQ(o.plan.status, PlanStatus::Reached) << o.plan.detail;
  EXPECT_EQ(o.plan.escapes_used, 0);
  EXPECT_EQ(o.plan.min_clearance_m, INFINITY);
  // the point descends along the segment, the arm along the joint-space segment, the contour
  // field leaves the contour where it is
  EXPECT_LT(planner().off_straight(s, o), 1e-12);
  // and gets there: within the point's 4 mm tolerance (the arm's is 1e-3 rad, the contour's last
  // station is its end)
  EXPECT_LE(o.plan.final_error_m, 4e-3 + 1e-12);
  EXPECT_GE(o.plan.length_m, (s.goal - s.start).norm() - 4e-3 - 1e-12);
}

TEST_P(Conformance, AnObstacleBesideThePathIsPassedKeepingTheMargin) {
  const Scene s = beside_scene(planner(), 0.04);
  const Outcome straight = planner().plan(Scene{}, 1);
  // the case is what it says: the straight path keeps only half the margin, the ends all of it
  ASSERT_NEAR(planner().clearance(s, straight), kMargin / 2, 1e-9);
  ASSERT_GE(planner().end_clearance(s), kMargin);
  const Outcome o = planner().plan(s, 1);
  expect_finite(s, o);
  EXPECT_EQ(o.plan.status, PlanStatus::Reached) << o.plan.detail;
  EXPECT_GE(o.plan.min_clearance_m, kMargin);
  EXPECT_GE(planner().clearance(s, o), kMargin);  // recomputed here, halfway between samples too
  EXPECT_GT(planner().off_straight(s, o), kMargin / 2);  // it did leave the straight path
  // longer than the straight path, but not absurdly
  EXPECT_GT(o.plan.length_m, straight.plan.length_m);
  EXPECT_LT(o.plan.length_m, 1.5 * straight.plan.length_m);
  EXPECT_NEAR(o.plan.final_error_m, straight.plan.final_error_m, 4e-3);
  RecordProperty("length_over_straight", std::to_string(o.plan.length_m / straight.plan.length_m));
  RecordProperty("clearance_mm", std::to_string(1e3 * o.plan.min_clearance_m));
}

TEST_P(Conformance, AStartInsideAnObstacleIsNeverAClearPathFromTheStart) {
  // (`urtrace plan` refuses such a scene before planning, exit 3: scenario/plan.cpp.) The planners
  // themselves: the point and the arm cannot leave and report a collision at once; the contour
  // field moves its first station out of the obstacle, so its path does not start at the start
  Scene s;
  s.obstacles = {sphere(s.start, 0.05, "on-start")};
  const Outcome o = planner().plan(s, 1);
  expect_finite(s, o);
  if (!planner().leaves_obstacles()) {
    EXPECT_EQ(o.plan.status, PlanStatus::Collision) << to_string(o.plan.status);
    EXPECT_FALSE(o.plan.detail.empty());
    EXPECT_LT(o.plan.min_clearance_m, 0);  // the result says how deep
    EXPECT_EQ(o.plan.iterations, 0);       // at the first step
  } else {
    EXPECT_EQ(o.plan.status, PlanStatus::Reached) << o.plan.detail;
    EXPECT_GT(planner().clearance(s, o), 0);
    EXPECT_GT((o.plan.points.front() - s.start).norm(), 0.05);  // outside the sphere
  }
}

TEST_P(Conformance, OneInputGivesOneResultBitForBit) {
  const Planner& p = planner();
  Scene trap;  // a sphere on the straight path, where the point and the arm stall and walk
  trap.obstacles = {sphere((trap.start + trap.goal) / 2, p.trap_radius_m(), "trap")};
  for (const Scene& s : {Scene{}, beside_scene(p, 0.04), trap}) {
    const Outcome a = p.plan(s, 7), b = p.plan(s, 7);
    expect_finite(s, a);
    expect_identical(a, b);
  }
  const Outcome seven = p.plan(trap, 7), eight = p.plan(trap, 8);
  if (p.walks()) {
    // the trap is one: the seed decides the walks, and so the path
    ASSERT_GT(seven.plan.escapes_used, 0);
    EXPECT_FALSE(same_path(seven, eight));
  } else {
    expect_identical(seven, eight);  // no random draws at all
  }
}

INSTANTIATE_TEST_SUITE_P(Planners, Conformance,
                         ::testing::Values(std::make_shared<const PointPlanner>(),
                                           std::make_shared<const WholeArmPlanner>(),
                                           std::make_shared<const ContourPlanner>(false),
                                           std::make_shared<const ContourPlanner>(true)),
                         [](const ::testing::TestParamInfo<std::shared_ptr<const Planner>>& i) {
                           return i.param->name();
                         });

}  // namespace
}  // namespace urtrace
