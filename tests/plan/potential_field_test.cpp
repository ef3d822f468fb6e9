#include "urtrace/plan/potential_field.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "support.hpp"
#include "urtrace/error.hpp"
#include "urtrace/robot/mjcf.hpp"
#include "urtrace/scenario/plan.hpp"

namespace urtrace {
namespace {

Obstacle sphere(Vec3 c, double r, std::string name = "s") {
  Obstacle o;
  o.name = std::move(name), o.type = ObstacleType::Sphere, o.center_m = c, o.radius_m = r;
  return o;
}

const Vec3 kStart(0.45, -0.25, 0.3), kGoal(0.45, 0.25, 0.3);

TEST(PointField, WithoutObstaclesThePathIsTheStraightSegment) {
  FieldParameters f;
  const PlanResult r = plan_point(f, {}, kStart, kGoal, {});
  ASSERT_EQ(r.status, PlanStatus::Reached);
  for (const Vec3& p : r.points) {
    // on the line through start and goal
    EXPECT_LT((p - kStart).cross((kGoal - kStart).normalized()).norm(), 1e-9);
  }
  EXPECT_NEAR(r.length_m, 0.5 - r.final_error_m, 1e-9);
  EXPECT_LT(r.final_error_m, DescentSettings{}.tolerance_m);
  EXPECT_NEAR(r.turning_rad, 0, 1e-6);
}

TEST(PointField, GoesAroundAnObstacleOnTheSegmentAndKeepsTheMargin) {
  for (FieldKind kind : {FieldKind::Paper, FieldKind::Khatib}) {
    FieldParameters f;
    f.kind = kind;
    if (kind == FieldKind::Khatib) f.k_r = 0, f.k_a = 10, f.k_o = 0.05;  // no start term
    DescentSettings s;
    for (double offset : {0.0, 0.02}) {  // exactly on the segment (a saddle), and off it
      const std::vector<Obstacle> obstacles{sphere({0.45 + offset, 0.0, 0.3}, 0.05)};
      const PlanResult r = plan_point(f, s, kStart, kGoal, obstacles);
      EXPECT_EQ(r.status, PlanStatus::Reached) << to_string(kind) << " offset " << offset;
      EXPECT_LT(r.final_error_m, s.tolerance_m);
      EXPECT_GE(r.min_clearance_m, s.margin_m) << to_string(kind) << " offset " << offset;
    }
  }
}

TEST(PointField, GoalNextToAnObstacleIsReachedWithTheGnronFactorOnly) {
  // the goal 1 cm from the obstacle's surface, inside its range (Ge & Cui's GNRON case)
  const std::vector<Obstacle> obstacles{sphere({0.45, 0.31, 0.3}, 0.05)};
  FieldParameters f;
  f.kind = FieldKind::Khatib;
  f.k_a = 10, f.k_o = 0.05, f.influence_m = 0.1;
  DescentSettings s;
  s.margin_m = 0.005;
  f.gnron_n = 2;
  const PlanResult fixed = plan_point(f, s, kStart, kGoal, obstacles);
  EXPECT_EQ(fixed.status, PlanStatus::Reached);
  EXPECT_LT(fixed.final_error_m, s.tolerance_m);
  f.gnron_n = 0;  // plain FIRAS: the repulsion holds the point off the goal
  const PlanResult plain = plan_point(f, s, kStart, kGoal, obstacles);
  EXPECT_NE(plain.status, PlanStatus::Reached);
  EXPECT_GT(plain.final_error_m, s.tolerance_m);
}

TEST(PointField, ATrapEndsAsLocalMinimumOrEscapesNeverLoops) {
  // a cup of spheres open towards the start, the goal behind it
  std::vector<Obstacle> cup;
  for (int i = -3; i <= 3; ++i) cup.push_back(sphere({0.45 + 0.04 * i, 0.08, 0.3}, 0.03));
  cup.push_back(sphere({0.33, 0.02, 0.3}, 0.03));
  cup.push_back(sphere({0.57, 0.02, 0.3}, 0.03));
  FieldParameters f;
  f.kind = FieldKind::Khatib;
  f.k_a = 10, f.k_o = 0.5, f.influence_m = 0.1;
  DescentSettings s;
  s.max_iterations = 20000;
  const PlanResult r = plan_point(f, s, kStart, kGoal, cup);
  EXPECT_TRUE(r.status == PlanStatus::LocalMinimum || r.status == PlanStatus::Reached)
      << to_string(r.status);
  EXPECT_LT(r.iterations, s.max_iterations);
  EXPECT_GT(r.escapes_used, 0);
  EXPECT_GT(r.min_clearance_m, 0);
  // without escapes the same trap is a local minimum at once
  s.escapes = 0;
  EXPECT_EQ(plan_point(f, s, kStart, kGoal, cup).status, PlanStatus::LocalMinimum);
}

// the arm's MJCF with the obstacles as geoms MuJoCo can collide with
std::string mjcf_with(const RobotModel& robot, const std::vector<Obstacle>& obstacles) {
  PlantOptions o;
  o.contacts = true;
  std::string xml = generate_mjcf(robot, o);
  std::ostringstream g;
  for (const Obstacle& ob : obstacles) {
    g << "    <geom contype=\"0\" conaffinity=\"1\" ";
    if (ob.type == ObstacleType::Sphere)
      g << "type=\"sphere\" size=\"" << ob.radius_m << "\" pos=\"" << ob.center_m.transpose()
        << "\"";
    if (ob.type == ObstacleType::Capsule)
      g << "type=\"capsule\" size=\"" << ob.radius_m << "\" fromto=\"" << ob.from_m.transpose()
        << " " << ob.to_m.transpose() << "\"";
    if (ob.type == ObstacleType::Box)
      g << "type=\"box\" size=\"" << ob.half_extents_m.transpose() << "\" pos=\""
        << ob.center_m.transpose() << "\"";
    g << "/>\n";
  }
  const std::size_t at = xml.find("  </worldbody>");
  return xml.insert(at, g.str());
}

TEST(WholeArm, ClearanceAgreesWithMuJoCoCollisionDetection) {
  const RobotModel& robot = robot_model("ur5");
  Obstacle cap;
  cap.name = "c", cap.type = ObstacleType::Capsule;
  cap.from_m = {0.3, -0.3, 0.1}, cap.to_m = {0.3, 0.3, 0.5}, cap.radius_m = 0.05;
  Obstacle box;
  box.name = "b", box.type = ObstacleType::Box;
  box.center_m = {-0.3, 0.2, 0.3}, box.half_extents_m = {0.1, 0.15, 0.2};
  const std::vector<Obstacle> obstacles{sphere({0.2, 0.3, 0.4}, 0.12), cap, box};
  const MjModelPtr m = load_mjcf(mjcf_with(robot, obstacles));
  const MjDataPtr d = make_data(*m);
  std::mt19937_64 rng(17);
  int free = 0, touching = 0;
  for (int t = 0; t < 3000; ++t) {
    const Joints q = testing::random_joints(rng);
    const double c = arm_clearance(robot, q, obstacles);
    for (int j = 0; j < 6; ++j) d->qpos[j] = q[j];
    mj_forward(m.get(), d.get());
    if (c > 1e-3) {
      EXPECT_EQ(d->ncon, 0) << "clearance " << c << " but MuJoCo sees contact, trial " << t;
      ++free;
    } else if (c < -1e-3) {
      EXPECT_GT(d->ncon, 0) << "clearance " << c << " but MuJoCo sees none, trial " << t;
      ++touching;
    }
  }
  EXPECT_GT(free, 300);
  EXPECT_GT(touching, 300);
}

TEST(WholeArm, ToolPathClearanceIsTheArmsClearanceAtTheConfigurationsThatMadeThePath) {
  // a smooth joint path that keeps the tool pointing down (q2 + q3 + q4 = -π/2, q5 = -π/2, the
  // wrist 3 undoing the base's turn), its tool points by FK, and a sphere at the elbow of the
  // middle configuration, far from the tool: IK along the points must recover the configurations,
  // so the clearance is theirs, computed here without IK
  const RobotModel& robot = robot_model("ur5");
  constexpr double kHalfPi = std::numbers::pi / 2;
  std::vector<Joints> q;
  std::vector<Vec3> points;
  for (int k = 0; k <= 200; ++k) {
    const double s = k / 200.0, w = s * s * (3 - 2 * s);
    Joints j;
    j[0] = 0.3 + 0.9 * w;
    j[1] = -1.9 + 0.4 * w, j[2] = 1.6 - 0.4 * w;
    j[3] = -kHalfPi - j[1] - j[2], j[4] = -kHalfPi;
    j[5] = 0.2 + 0.9 * w;
    q.push_back(j);
    points.push_back(forward_kinematics(robot, j).p);
  }
  const Mat3 R = forward_kinematics(robot, q[0]).R;
  for (const Joints& j : q)
    ASSERT_LT((forward_kinematics(robot, j).R - R).norm(), 1e-9)
        << "the test's path turns the tool";
  const std::vector<Obstacle> at_elbow{sphere(link_frames(robot, q[100])[2].p, 0.05)};
  double want = INFINITY;
  int want_at = -1;
  for (std::size_t k = 0; k < q.size(); ++k) {
    const double c = arm_clearance(robot, q[k], at_elbow);
    if (c < want) want = c, want_at = int(k);
  }
  ASSERT_LT(want, 0);  // the arm runs through the sphere
  for (const Vec3& p : points) ASSERT_GT(point_clearance(at_elbow, p), 0.05);  // the tool does not
  const ToolPathClearance got = tool_path_arm_clearance(robot, R, points, q[0], at_elbow);
  EXPECT_NEAR(got.min_clearance_m, want, 1e-9);
  EXPECT_EQ(got.at, want_at);
  EXPECT_EQ(got.unreachable, -1);
  // a point out of reach ends the walk there
  points.push_back(Vec3(3, 0, 0.3));
  EXPECT_EQ(tool_path_arm_clearance(robot, R, points, q[0], at_elbow).unreachable,
            int(points.size()) - 1);
}

TEST(WholeArm, PlansPastObstaclesKeepingTheMargin) {
  const Scenario s = load_scenario("ur5-whole-arm");
  const PlanOutput out = plan(s, {});
  EXPECT_EQ(out.result.status, PlanStatus::Reached);
  EXPECT_GE(out.result.min_clearance_m, s.plan.descent.margin_m);
  // re-checked here from the saved joint path
  for (const Joints& q : out.result.q)
    EXPECT_GE(arm_clearance(robot_model("ur5"), q, s.plan.obstacles), s.plan.descent.margin_m);
  EXPECT_LT(out.result.final_error_m, 1e-3);
}

TEST(PaperApf, TunedIntensitiesBeatTheDefaults) {
  const Scenario s = load_scenario("paper-apf");
  PlanRequest r;
  r.tune = true;
  r.tuning.settings.np = 10;
  r.tuning.settings.generations = 10;
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "paper_apf_tuned";
  std::filesystem::remove_all(dir);
  const PlanOutput out = plan(s, r);
  EXPECT_FALSE(std::filesystem::exists(dir));  // computed, not written
  write_plan(dir, out);
  EXPECT_LT(out.summary["tuning"]["best_fitness"].get<double>(),
            out.summary["tuning"]["default_fitness"].get<double>());
  EXPECT_EQ(out.result.status, PlanStatus::Reached);
  EXPECT_GE(out.result.min_clearance_m, s.plan.descent.margin_m - 1e-9);
  for (const char* f : {"path.csv", "summary.json", "potential.csv", "history.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
}

TEST(ContourField, StaysOnTheContourAwayFromTheObstacle) {
  const Contour c = make_circle({0.1, 0, 0.3}, 0.4, Vec3::UnitZ(), 0, true);
  const std::vector<Obstacle> obstacles{sphere({0.1, 0.4, 0.27}, 0.04)};
  FieldParameters f;
  f.k_a = 4230, f.k_o = 2389, f.influence_m = 0.08;
  for (bool lift : {false, true}) {
    DescentSettings s;
    s.lift_only = lift;
    const ContourFollowResult r = follow_contour(f, s, c, obstacles, 600);
    EXPECT_EQ(r.plan.status, PlanStatus::Reached);
    EXPECT_GT(r.plan.min_clearance_m, 0.02);
    EXPECT_GT(r.deviation_max_m, 0.02);  // it did bend
    for (std::size_t k = 0; k < r.plan.points.size(); ++k) {
      const Vec3 station = c.point_at(c.length_m() * double(k) / 600);
      // farther than the obstacle's range from the obstacle: on the contour (to 1 µm)
      if (distance_to(obstacles[0], station).d > f.influence_m + 0.05) {
        EXPECT_LT(c.distance(r.plan.points[k]), 1e-6) << "sample " << k;
      }
    }
    if (lift) {
      for (const Vec3& p : r.plan.points) EXPECT_GE(p.z(), 0.3 - 1e-12);
    }
  }
}

// the paper scenario's contour field: the circle of paper-pdc-apf and its sphere
struct PaperContour {
  Contour circle = make_circle({0.1, 0, 0.3}, 0.4, Vec3::UnitZ(), 0, true);
  Vec3 centre{0.1, 0.4, 0.27};
  double radius = 0.04;
  FieldParameters field;
  PaperContour() { field.k_a = 4230, field.k_o = 2389, field.influence_m = 0.08; }
  std::vector<Obstacle> obstacles() const { return {sphere(centre, radius)}; }
};

// ∇ of the Khatib potential ½k_o(1/d − 1/d0)² of a sphere, d = |p − o| − r, written out here
// by the chain rule: ∇U = k_o (1/d − 1/d0) (−1/d²) (p − o)/|p − o| within d0, else 0
Vec3 khatib_sphere_gradient(const Vec3& p, const Vec3& o, double r, double k_o, double d0) {
  const double d = (p - o).norm() - r;
  if (d >= d0) return Vec3::Zero();
  return -k_o * (1 / d - 1 / d0) / (d * d) * (p - o).normalized();
}

// summed turning angles of a polyline (of any dimension), computed here
template <typename V>
double summed_turning(const std::vector<V>& pts) {
  double sum = 0;
  for (std::size_t i = 1; i + 1 < pts.size(); ++i) {
    const V a = pts[i] - pts[i - 1], b = pts[i + 1] - pts[i];
    sum += std::acos(std::clamp(a.dot(b) / (a.norm() * b.norm()), -1.0, 1.0));
  }
  return sum;
}

TEST(ContourField, TheTestsOwnKhatibGradientMatchesFiniteDifferencesOfThePotential) {
  // the oracle below, checked against the potential itself at points across the range
  const PaperContour pc;
  const double k_o = pc.field.k_o, d0 = pc.field.influence_m;
  auto U = [&](const Vec3& p) {
    const double d = (p - pc.centre).norm() - pc.radius;
    return d < d0 ? 0.5 * k_o * std::pow(1 / d - 1 / d0, 2) : 0.0;
  };
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uni(-1, 1);
  for (int t = 0; t < 200; ++t) {
    const Vec3 dir = Vec3(uni(rng), uni(rng), uni(rng)).normalized();
    const Vec3 p = pc.centre + (pc.radius + 0.01 + 0.06 * (uni(rng) + 1) / 2) * dir;
    const Vec3 g = khatib_sphere_gradient(p, pc.centre, pc.radius, k_o, d0);
    Vec3 fd;
    const double h = 1e-7;
    for (int i = 0; i < 3; ++i)
      fd[i] = (U(p + h * Vec3::Unit(i)) - U(p - h * Vec3::Unit(i))) / (2 * h);
    // central differences with h = 1e-7 m, 1 to 7 cm from the surface: truncation (h/d)² and
    // rounding eps·U/h relative errors both far below 1e-5
    EXPECT_LT((g - fd).norm(), 1e-5 * g.norm() + 1e-9) << "trial " << t;
  }
}

TEST(ContourField, EveryStationIsAnEquilibriumToTheTolerance) {
  const PaperContour pc;
  for (bool lift : {true, false}) {
    DescentSettings s;
    s.lift_only = lift;
    const int n = 600;
    const ContourFollowResult r = follow_contour(pc.field, s, pc.circle, pc.obstacles(), n);
    ASSERT_EQ(r.plan.status, PlanStatus::Reached) << r.plan.detail;
    ASSERT_EQ(r.plan.points.size(), std::size_t(n + 1));
    EXPECT_EQ(r.equilibrium_tolerance_m, s.equilibrium_tolerance_m);
    // the residual recomputed here from the returned points alone
    double worst = 0;
    int bent = 0;
    for (int k = 0; k <= n; ++k) {
      const double arc = pc.circle.length_m() * k / n;
      const Vec3 c = pc.circle.point_at(arc), t = pc.circle.tangent_at(arc).normalized();
      const Eigen::Matrix3d P =
          lift ? Eigen::Matrix3d(Vec3::UnitZ() * Vec3::UnitZ().transpose())
               : Eigen::Matrix3d(Eigen::Matrix3d::Identity() - t * t.transpose());
      const Vec3& x = r.plan.points[k];
      ASSERT_GT((x - pc.centre).norm(), pc.radius) << "station " << k << " inside the sphere";
      const Vec3 F =
          pc.field.k_a * (x - c) +
          P * khatib_sphere_gradient(x, pc.centre, pc.radius, pc.field.k_o, pc.field.influence_m);
      const double residual = F.norm() / pc.field.k_a;
      // the tolerance, plus 1e-13 m for the rounding of two ~400 N terms recomputed here
      EXPECT_LE(residual, s.equilibrium_tolerance_m + 1e-13)
          << (lift ? "lift" : "across") << " station " << k;
      worst = std::max(worst, residual);
      if ((x - c).norm() > 1e-3) ++bent;
    }
    EXPECT_NEAR(r.equilibrium_residual_max_m, worst, 1e-13);
    EXPECT_GT(bent, 20) << "the field bent the contour";  // the check is not a trivial one
    EXPECT_GT(r.plan.iterations, 0);
  }
}

TEST(ContourField, LiftAboveASphereSolvesTheScalarBalance) {
  // a straight line 3 cm above a sphere's centre (through the sphere): at the station right above
  // the centre the equilibrium height h above the line solves k_a h = k_o (1/d − 1/d0)/d² with
  // d = h + 0.03 − r, found here by plain bisection
  const Vec3 o(0.3, 0, 0.27);
  const double r = 0.04;
  const Contour line = make_line({0.3, -0.2, 0.3}, {0.3, 0.2, 0.3});
  FieldParameters f;
  f.k_a = 4230, f.k_o = 2389, f.influence_m = 0.08;
  DescentSettings s;
  s.lift_only = true;
  const int n = 400;  // station n/2 is right above the centre
  const ContourFollowResult res = follow_contour(f, s, line, {sphere(o, r)}, n);
  ASSERT_EQ(res.plan.status, PlanStatus::Reached) << res.plan.detail;
  ASSERT_LT((line.point_at(line.length_m() / 2) - Vec3(0.3, 0, 0.3)).norm(), 1e-12);
  auto g = [&](double h) {
    const double d = h + 0.03 - r;
    return f.k_a * h - (d < f.influence_m ? f.k_o * (1 / d - 1 / f.influence_m) / (d * d) : 0);
  };
  // g → −∞ as d → 0+ and g > 0 at d = d0, increasing between: one root
  double lo = r - 0.03 + 1e-12, hi = r - 0.03 + f.influence_m;
  for (int i = 0; i < 200; ++i) (g(0.5 * (lo + hi)) < 0 ? lo : hi) = 0.5 * (lo + hi);
  const double h = 0.5 * (lo + hi);
  const Vec3 x = res.plan.points[n / 2];
  EXPECT_NEAR(x.x(), 0.3, 1e-15);
  EXPECT_NEAR(x.y(), 0.0, 1e-15);
  // on this line dG/dh ≥ k_a, so |h − h*| ≤ |G|/k_a ≤ the tolerance
  EXPECT_NEAR(x.z() - 0.3, h, s.equilibrium_tolerance_m);
  EXPECT_GT(h, 0.05);  // a real lift: the sphere's top is at 0.31, 1 cm above the line
}

TEST(ContourField, LiftedCircleTurnsNoMoreThanTheCircleAndTheDetourTogether) {
  // the lifted circle x(s) = circle(s) + z(s) e_z lies on the circle's cylinder: its curvature is
  // sqrt(κ_g² + κ_n²), κ_g that of the unrolled curve (s, z) and κ_n ≤ 1/R, so its summed
  // turning is at most the circle's plus the unrolled curve's, and at least the unrolled curve's
  const PaperContour pc;
  DescentSettings s;
  s.lift_only = true;
  const int n = 600;
  const ContourFollowResult bent = follow_contour(pc.field, s, pc.circle, pc.obstacles(), n);
  const ContourFollowResult free = follow_contour(pc.field, s, pc.circle, {}, n);
  ASSERT_EQ(bent.plan.status, PlanStatus::Reached);
  std::vector<Eigen::Vector2d> unrolled;
  for (int k = 0; k <= n; ++k)
    unrolled.emplace_back(pc.circle.length_m() * k / n, bent.plan.points[k].z());
  const double circle = summed_turning(free.plan.points), detour = summed_turning(unrolled);
  const double turning = summed_turning(bent.plan.points);
  EXPECT_NEAR(bent.plan.turning_rad, turning, 1e-9);
  EXPECT_NEAR(circle, 2 * std::numbers::pi * (n - 1) / n, 1e-9);  // 599 turns of 2π/600
  // margin 0.01 rad: the discrete angles obey the continuous bounds only to O(Δs) per station
  EXPECT_LE(turning, circle + detour + 0.01);
  EXPECT_GE(turning, detour - 0.01);
  EXPECT_GT(turning, circle);  // the lift costs turning of its own
  EXPECT_GT(detour, 1.0);      // and is a real detour (it rises 9 cm and comes down)
}

TEST(ContourField, ANonPositiveAttractionIsRefusedNamingKa) {
  const PaperContour pc;
  for (double k_a : {0.0, -1.0}) {
    FieldParameters f = pc.field;
    f.k_a = k_a;
    try {
      (void)follow_contour(f, {}, pc.circle, pc.obstacles(), 600);
      FAIL() << "k_a " << k_a;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::BadInput);
      const std::string want =
          std::string("k_a must be positive and finite, got ") + (k_a == 0 ? "0" : "-1");
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    }
  }
}

TEST(ContourField, AStationThatDoesNotConvergeIsAStatusNamingIt) {
  const PaperContour pc;
  for (bool lift : {true, false}) {
    DescentSettings s;
    s.lift_only = lift;
    s.equilibrium_max_iterations = 1;  // too few for the stations near the sphere
    const ContourFollowResult r = follow_contour(pc.field, s, pc.circle, pc.obstacles(), 600);
    EXPECT_EQ(r.plan.status, PlanStatus::NotConverged);
    EXPECT_STREQ(to_string(r.plan.status), "not_converged");
    for (const char* part : {"station ", "contour point (", "residual |F|/k_a", "tolerance 1e-07"})
      EXPECT_NE(r.plan.detail.find(part), std::string::npos) << part << " in " << r.plan.detail;
    EXPECT_GT(r.equilibrium_residual_max_m, s.equilibrium_tolerance_m);
  }
}

TEST(PlanScenes, BadScenesAreRefusedNamingWhat) {
  Scenario s = load_scenario("paper-apf");
  const PlanRequest r;
  s.plan.obstacles.push_back(sphere(*s.plan.start_m, 0.01, "on-start"));
  try {
    (void)plan(s, r);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Infeasible);
    EXPECT_NE(std::string(e.what()).find(
                  "the start (0.4500, -0.2500, 0.3000) m lies inside obstacle 'on-start'"),
              std::string::npos)
        << e.what();
  }
  Scenario arm = load_scenario("ur5-whole-arm");
  arm.plan.goal_m = Vec3(1.2, 0, 0.3);
  try {
    (void)plan(arm, r);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Infeasible);
    EXPECT_NE(
        std::string(e.what()).find("the goal (1.2000, 0.0000, 0.3000) m is out of the arm's reach"),
        std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace urtrace
