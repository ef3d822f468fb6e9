#include "urtrace/sim/reference.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "mujoco_guard.hpp"
#include "urtrace/error.hpp"
#include "urtrace/robot/mjcf.hpp"
#include "urtrace/scenario/track.hpp"

namespace urtrace {
namespace {

std::string infeasible_message(const Scenario& s, ControllerKind kind) {
  try {
    (void)prepare_track(s, kind);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Infeasible);
    return e.what();
  }
  return "no error";
}

TEST(ContourReference, ForwardKinematicsOfEverySampleLiesOnTheContour) {
  const testing::MujocoWarningGuard guard;
  for (const char* name : {"paper-linear", "paper-circular"}) {
    const Scenario s = load_scenario(name);
    const TrackingModel p = prepare_track(s, ControllerKind::Pdc);
    const RobotModel& robot = *p.robot;
    double worst = 0, worst_rot = 0;
    for (int k = 0; k < p.reference.samples(); ++k) {
      const Pose f = forward_kinematics(robot, p.reference.q[k]);
      worst = std::max(worst, p.contour.distance(f.p));
      worst = std::max(worst, (f.p - p.reference.x[k]).norm());
      worst_rot = std::max(worst_rot, (f.R - s.tool_rotation).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-9) << name;
    EXPECT_LT(worst_rot, 1e-9) << name;
    // the reference starts and ends at rest, on the contour's ends
    EXPECT_EQ(p.reference.dq.front().norm(), 0.0);
    EXPECT_EQ(p.reference.dq.back().norm(), 0.0);
  }
}

TEST(ContourReference, VelocitiesAreTheDerivativeOfThePositions) {
  const testing::MujocoWarningGuard guard;
  const Scenario s = load_scenario("paper-circular");
  const TrackingModel p = prepare_track(s, ControllerKind::Tdc);
  const Reference& r = p.reference;
  double worst = 0;
  for (int k = 1; k + 1 < r.samples(); ++k) {
    const Joints fd = (r.q[k + 1] - r.q[k - 1]) / (2 * r.dt_s);
    worst = std::max(worst, (fd - r.dq[k]).cwiseAbs().maxCoeff());
  }
  // central differences at 1 ms: error ~ dt² |q'''| / 6, well below 1e-5 rad/s here
  EXPECT_LT(worst, 1e-5);
}

TEST(ContourReference, CircleKeepsTheBaseMonotonicAndInsideItsLimits) {
  const testing::MujocoWarningGuard guard;
  // DESIGN.md decision 4: for this circle the base runs from about -3.36 to 2.92 rad
  const TrackingModel p = prepare_track(load_scenario("paper-circular"), ControllerKind::Pdc);
  EXPECT_NEAR(p.reference.q.front()[0], -3.36, 0.01);
  EXPECT_NEAR(p.reference.q.back()[0], 2.92, 0.01);
  ASSERT_EQ(p.reference.segments.size(), 1u);
  EXPECT_EQ(p.reference.segments[0].master, 0);
  EXPECT_EQ(p.reference.segments[0].direction, 1);
  // the fastest joints are the base and wrist 3 (which turns with it to hold the tool). With the
  // tool pointing down the wrist centre lies above the flange, so the base angle is that of the
  // circle point, θ = atan2(y, x) ± acos(d4/ρ) + π/2 (reference/ur5.md §2), at the angle φ of
  // the quintic law over 2π in 9 s; its peak rate from central differences of that closed form
  const double c = 0.1, r = 0.4, T = 9.0, d4 = p.robot->d[3];
  auto theta = [&](double t, double branch) {
    const double tau = t / T;
    const double phi = 2 * std::numbers::pi *
                       (10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5));
    const double x = c + r * std::cos(phi), y = r * std::sin(phi);
    return std::atan2(y, x) + branch * std::acos(d4 / std::hypot(x, y));
  };
  double peak_plus = 0, peak_minus = 0;
  const double h = 1e-5;
  for (double t = 0.01; t < T - 0.01; t += 1e-3) {
    for (double branch : {1.0, -1.0}) {
      double rate = (theta(t + h, branch) - theta(t - h, branch)) / (2 * h);
      if (std::abs(rate) > 10) continue;  // atan2's jump across ±π
      double& peak = branch > 0 ? peak_plus : peak_minus;
      peak = std::max(peak, std::abs(rate));
    }
  }
  double peak = 0;
  for (const auto& dq : p.reference.dq) peak = std::max(peak, dq.cwiseAbs().maxCoeff());
  // sampled at 1 ms against the closed form's continuous peak: agree to 1e-5 relative
  EXPECT_TRUE(std::abs(peak - peak_plus) < 1e-5 * peak || std::abs(peak - peak_minus) < 1e-5 * peak)
      << peak << " vs " << peak_plus << " / " << peak_minus;
}

TEST(ContourReference, UnreachablePointIsNamedWithItsTime) {
  const testing::MujocoWarningGuard guard;
  const std::string m =
      infeasible_message(load_scenario("paper-table1-literal"), ControllerKind::Pdc);
  EXPECT_NE(m.find("contour point (0.4900, 0.4900, 1.0472) m at t = 0.000 s is unreachable: out "
                   "of reach by 0.37858 m"),
            std::string::npos)
      << m;
}

TEST(ContourReference, TooFastIsRefusedNamingJointAndTime) {
  const testing::MujocoWarningGuard guard;
  Scenario s = load_scenario("paper-circular");
  s.contour.duration_s = 4.0;  // peak base speed 1.77 × 9/4 = 4 rad/s > π
  const std::string m = infeasible_message(s, ControllerKind::Tdc);
  EXPECT_NE(m.find("exceeds joint 1's speed limit of 3.142 rad/s at t = "), std::string::npos) << m;
}

TEST(ContourReference, PdcRefusesAMasterThatReverses) {
  const testing::MujocoWarningGuard guard;
  Scenario s = load_scenario("paper-linear");
  s.contour.type = ContourType::Polyline;
  s.contour.points_m = {Vec3(0.45, -0.138, 0.3), Vec3(0.45, 0.138, 0.3), Vec3(0.45, 0.0, 0.3)};
  s.contour.duration_s = 4.0;
  const std::string m = infeasible_message(s, ControllerKind::Pdc);
  // the vertex at s = 0.276 of 0.414 m is reached at τ ≈ 0.59 of the quintic law, t ≈ 2.36 s
  EXPECT_NE(m.find("joint 1 (q1 = "), std::string::npos) << m;
  EXPECT_NE(m.find("stops or reverses at t = 2.3"), std::string::npos) << m;
  EXPECT_NE(m.find("master_joint = \"auto\""), std::string::npos) << m;
  EXPECT_NE(m.find("near (0.4500, 0.1379, 0.3000) m"), std::string::npos) << m;
  // the same contour is fine for time-domain control
  EXPECT_NO_THROW((void)prepare_track(s, ControllerKind::Tdc));
}

TEST(MasterSegments, AutoKeepsTheBaseOnThePaperCircle) {
  const testing::MujocoWarningGuard guard;
  // the base and wrist 3 both turn by 2π (wrist 3 holds the tool's orientation): the tie goes
  // to the base, the paper's master
  Scenario s = load_scenario("paper-circular");
  s.master_joint = kAutoMaster;
  const TrackingModel p = prepare_track(s, ControllerKind::Pdc);
  ASSERT_EQ(p.reference.segments.size(), 1u);
  EXPECT_EQ(p.reference.segments[0].master, 0);
  const Joints travel = p.reference.q.back() - p.reference.q.front();
  EXPECT_NEAR(travel[0], 2 * std::numbers::pi, 1e-9);
  EXPECT_NEAR(travel[5], travel[0], 1e-6);
}

TEST(MasterSegments, AutoTakesTheLargestMonotonicTravel) {
  const testing::MujocoWarningGuard guard;
  // a vertical line: the base barely turns; the master is whichever joint the samples show
  // moving one way only and furthest
  Scenario s = load_scenario("ur5-small-circle");
  s.contour.type = ContourType::Line;
  s.contour.points_m = {Vec3(0.45, 0, 0.2), Vec3(0.45, 0, 0.45)};
  s.contour.duration_s = 3;
  const TrackingModel p = prepare_track(s, ControllerKind::Pdc);
  const auto& q = p.reference.q;
  int expected = -1;
  double best = 0;
  for (int j = 0; j < 6; ++j) {
    bool up = true, down = true;
    for (std::size_t k = 1; k < q.size(); ++k) {
      up = up && q[k][j] >= q[k - 1][j] - 1e-12;
      down = down && q[k][j] <= q[k - 1][j] + 1e-12;
    }
    const double travel = std::abs(q.back()[j] - q.front()[j]);
    if ((up || down) && travel > best + 1e-6) expected = j, best = travel;
  }
  ASSERT_GE(expected, 0);
  ASSERT_EQ(p.reference.segments.size(), 1u);
  EXPECT_EQ(p.reference.segments[0].master, expected);
}

TEST(MasterSegments, ASmallCircleIsSplitBetweenMastersThatEachMoveOneWay) {
  const testing::MujocoWarningGuard guard;
  const Scenario s = load_scenario("ur5-small-circle");
  const TrackingModel p = prepare_track(s, ControllerKind::Pdc);
  const Reference& r = p.reference;
  ASSERT_GT(r.segments.size(), 1u);
  EXPECT_EQ(r.segments.front().first, 0);
  EXPECT_EQ(r.segments.back().last, int(r.path_q.size()) - 1);
  EXPECT_EQ(r.segments.back().end_sample, r.samples() - 1);
  for (std::size_t i = 0; i < r.segments.size(); ++i) {
    const MasterSegment& g = r.segments[i];
    if (i > 0) {
      EXPECT_EQ(g.first, r.segments[i - 1].last);  // contiguous, sharing the boundary node
      EXPECT_GT(g.end_sample, r.segments[i - 1].end_sample);
    }
    for (int k = g.first + 1; k <= g.last; ++k) {
      // strictly monotonic master
      ASSERT_GT(g.direction * (r.path_q[k][g.master] - r.path_q[k - 1][g.master]), 0)
          << "segment " << i << " node " << k;
      // the hand-over keeps every slave within twice the master's rate along the path
      if (k < g.last) {
        const Joints& t = r.path_tangent[k];
        EXPECT_LE(t.cwiseAbs().maxCoeff(), 2 * std::abs(t[g.master]) + 1e-12) << k;
      }
    }
    // every node lies on the time samples' path
    for (int k = g.first; k <= g.last; ++k)
      ASSERT_LT(p.contour.distance(forward_kinematics(*p.robot, r.path_q[k]).p), 1e-9);
  }
  // a fixed master on the same contour is refused, pointing at "auto"
  Scenario fixed = s;
  fixed.master_joint = 0;
  const std::string m = infeasible_message(fixed, ControllerKind::Pdc);
  EXPECT_NE(m.find("joint 1 (q1 = "), std::string::npos) << m;
  EXPECT_NE(m.find("master_joint = \"auto\""), std::string::npos) << m;
  EXPECT_NO_THROW((void)prepare_track(fixed, ControllerKind::Tdc));
}

TEST(MasterSegments, APathWhoseLeaderChangesEveryFewSamplesIsRefused) {
  const testing::MujocoWarningGuard guard;
  // every 3 ms the lead passes between joints 1 and 2, each reversing in turn; the others wobble
  // too: no joint moves one way throughout, and no master could lead for 10 ms
  Reference r;
  Joints q = Joints::Zero();
  for (int k = 0; k < 60; ++k) {
    const int phase = (k / 3) % 4;
    Joints t = Joints::Constant(phase % 2 ? 0.01 : -0.01);
    t[phase % 2] = phase < 2 ? 1 : -1;
    q += 0.001 * t;
    r.q.push_back(q);
    r.x.push_back(Vec3(0.4, 0.1 * k, 0.3));
    r.path_q.push_back(q);
    r.path_tangent.push_back(t);
    r.path_gravity.push_back(Joints::Zero());
  }
  choose_master_segments(r, kAutoMaster);
  EXPECT_TRUE(r.segments.empty());
  EXPECT_NE(r.position_domain_error.find("no joint moves monotonically for 10 ms around t = "),
            std::string::npos)
      << r.position_domain_error;
  EXPECT_NE(r.position_domain_error.find("position-domain control cannot follow this contour"),
            std::string::npos);
  EXPECT_THROW(require_position_domain(r), Error);
}

TEST(MasterSegments, ALongSlowContourIsNotAStallingMaster) {
  // the quintic start of a 300 s line moves the base by less than an ulp per sample: its first
  // samples repeat the start to the last bit, or even step back by an ulp of IK round-off, while
  // the tangent says the path goes on. Such samples are not a stalling master; they are dropped
  Reference r;
  Joints t = Joints::Constant(0.1);
  t[0] = 1;
  for (int k = 0; k < 50; ++k) {
    // 20 samples that do not move (one a round-off step back), then motion
    Joints q = Joints::Constant(1.0);
    if (k == 7) q[0] = std::nextafter(1.0, 0.0);
    if (k >= 20) q += 1e-4 * (k - 19) * t;
    r.q.push_back(q);
    r.x.push_back(Vec3(0.45, 0.001 * k, 0.3));
    r.path_q.push_back(q);
    r.path_tangent.push_back(t);
    r.path_gravity.push_back(Joints::Zero());
  }
  choose_master_segments(r, 0);
  ASSERT_EQ(r.segments.size(), 1u) << r.position_domain_error;
  EXPECT_EQ(r.segments[0].master, 0);
  // the nodes keep the start, then only samples that progress: strictly increasing in the master
  ASSERT_EQ(r.path_q.size(), 31u);
  for (std::size_t i = 1; i < r.path_q.size(); ++i) EXPECT_GT(r.path_q[i][0], r.path_q[i - 1][0]);
  EXPECT_EQ(r.segments[0].end_sample, 49);
}

TEST(StepReference, IsSpeedLimitedAndSynchronised) {
  const testing::MujocoWarningGuard guard;
  const RobotModel& robot = robot_model("ur5");
  const MjModelPtr m = load_robot(robot);
  Joints a = Joints::Zero(), b = Joints::Zero();
  b << 0.5, -1.0, 0.3, 0, 3.0, 0;
  const Reference r = make_step_reference(robot, *m, a, b, 0, StepShape::Ramp, 2.0, 0.001);
  for (const auto& dq : r.dq)
    for (int j = 0; j < 6; ++j) EXPECT_LE(std::abs(dq[j]), robot.speed_max[j] + 1e-12);
  EXPECT_LT((r.q.back() - b).norm(), 1e-12);
  // joint 5 has the largest move: it runs at its speed limit
  EXPECT_NEAR(r.dq[10][4], robot.speed_max[4], 1e-12);
  EXPECT_NEAR(r.dq[10][0] / r.dq[10][4], 0.5 / 3.0, 1e-12);
}

}  // namespace
}  // namespace urtrace
