#include "urtrace/control/controllers.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace urtrace {
namespace {

// a straight joint-space reference whose master (joint 1) moves from 0 to slope[0] rad
Reference line_reference(const Joints& slope) {
  Reference r;
  r.dt_s = 0.001;
  for (int k = 0; k <= 100; ++k) {
    const Joints q = slope * (k / 100.0);
    r.q.push_back(q);
    r.dq.push_back(slope * 10.0);  // master at 10 rad/s
    r.gravity.push_back(Joints::Constant(1.5));
    r.x.push_back(Vec3::Zero());
    r.path_q.push_back(q);
    r.path_tangent.push_back(slope);
    r.path_gravity.push_back(Joints::Constant(1.5));
  }
  r.segments.push_back({0, slope[0] > 0 ? 1.0 : -1.0, 0, 100, 100});
  return r;
}

Gains gains(double kp, double kd, double ki) {
  Gains g;
  g.kp.setConstant(kp);
  g.kd.setConstant(kd);
  g.ki.setConstant(ki);
  return g;
}

TEST(TimeDomainPid, OnTheReferenceOnlyTheGravityFeedForwardActs) {
  Joints slope;
  slope << 1, 0.5, -0.25, 2, 0, -1;
  const Reference r = line_reference(slope);
  const RobotModel& robot = robot_model("ur5");
  auto c = make_controller(ControllerKind::Tdc, robot, r, gains(1e4, 100, 1e3), {});
  Joints tau, q_ref, dq_ref;
  c->compute(40, r.q[40], r.dq[40], tau, q_ref, dq_ref);
  EXPECT_LT((tau - Joints::Constant(1.5)).norm(), 1e-12);
  // an error of 1 mrad on joint 2: kp·e + ki·e·dt
  Joints q = r.q[41];
  q[1] -= 1e-3;
  c->compute(41, q, r.dq[41], tau, q_ref, dq_ref);
  EXPECT_NEAR(tau[1], 1.5 + 1e4 * 1e-3 + 1e3 * 1e-3 * 1e-3, 1e-12);
}

TEST(PositionDomainPid, SlaveReferenceFollowsTheMeasuredMasterWithoutBias) {
  Joints slope;
  slope << 1, 0.5, -0.25, 2, 0, -1;
  const Reference r = line_reference(slope);
  const RobotModel& robot = robot_model("ur5");
  ControllerOptions o;
  o.gravity_feedforward = false;
  auto c = make_controller(ControllerKind::Pdc, robot, r, gains(1e4, 100, 0), o);
  Joints tau, q_ref, dq_ref;
  // the master lags its time reference; slaves sit on q_sd(measured master) and move with
  // q̇_s = q_sd' q̇_m: only the master sees an error
  for (double qm_dot : {5.0, 0.05}) {  // above and below the 0.2 rad/s floor
    const double qm = 0.337;
    const Joints q = slope * qm;
    const Joints dq = slope * qm_dot;
    c->compute(50, q, dq, tau, q_ref, dq_ref);
    for (int j = 1; j < 6; ++j) {
      EXPECT_NEAR(q_ref[j], slope[j] * qm, 1e-12) << j;
      EXPECT_NEAR(tau[j], 0, 1e-9) << "joint " << j << " at q̇_m " << qm_dot;
    }
    EXPECT_NEAR(tau[0], 1e4 * (0.5 - qm) + 100 * (10 - qm_dot), 1e-9);
  }
}

TEST(PositionDomainPid, DerivativeActsPerRadianOfMaster) {
  Joints slope = Joints::Constant(0.5);
  slope[0] = 1;
  const Reference r = line_reference(slope);
  ControllerOptions o;
  o.gravity_feedforward = false;
  auto c = make_controller(ControllerKind::Pdc, robot_model("ur5"), r, gains(0, 100, 0), o);
  Joints tau, q_ref, dq_ref;
  Joints q = slope * 0.5, dq = slope * 2.0;
  dq[2] += 0.4;  // joint 3 moves 0.4 rad/s faster than q_sd' q̇_m
  c->compute(50, q, dq, tau, q_ref, dq_ref);
  EXPECT_NEAR(tau[2], 100 * (-0.4 / 2.0), 1e-9);  // e' = −0.4/q̇_m
}

TEST(PositionDomainPid, DerivativeOpposesTheSlaveVelocityErrorForEitherMasterDirection) {
  // a master that rises and one that falls along the same joint-space line; the measured master
  // moving either way, fast and below the 0.2 rad/s floor: the slaves' derivative torque must
  // always damp their velocity error, kd·δ/max(direction·q̇_m, floor)
  for (double direction : {1.0, -1.0}) {
    Joints slope;
    slope << direction, 0.5, -0.25, 2, 0.1, -1;
    const Reference r = line_reference(slope);
    ControllerOptions o;
    o.gravity_feedforward = false;
    auto c = make_controller(ControllerKind::Pdc, robot_model("ur5"), r, gains(0, 100, 0), o);
    for (double qm_dot : {2.0, -2.0, 0.05, -0.05}) {
      for (double error : {0.4, -0.4}) {
        Joints tau, q_ref, dq_ref;
        const double progress = 0.5;
        const Joints q = slope * progress;
        Joints dq = slope * direction * qm_dot;  // on the path: q̇_s = q_sd' q̇_m
        dq[2] += error;                          // joint 3 moves faster than its reference
        c->compute(50, q, dq, tau, q_ref, dq_ref);
        const double p_dot = std::max(direction * qm_dot, o.master_speed_floor_rad_s);
        EXPECT_LT(tau[2] * error, 0) << "direction " << direction << ", q̇_m " << qm_dot;
        EXPECT_NEAR(tau[2], -100 * error / p_dot, 1e-9);
        for (int j : {1, 3, 4, 5}) EXPECT_NEAR(tau[j], 0, 1e-9) << j;
      }
    }
  }
}

TEST(PositionDomainPid, IntegralGrowsWithTheMastersProgressInEitherDirection) {
  // ∫e dp over the progress p = direction·q_m: a slave held 1 mrad below its reference while the
  // master progresses by 0.1 rad gains ki·1e-3·0.1 of torque, rising or falling
  for (double direction : {1.0, -1.0}) {
    Joints slope = Joints::Constant(0.5);
    slope[0] = direction;
    const Reference r = line_reference(slope);
    ControllerOptions o;
    o.gravity_feedforward = false;
    auto c = make_controller(ControllerKind::Pdc, robot_model("ur5"), r, gains(0, 0, 1e3), o);
    Joints tau, q_ref, dq_ref;
    for (int i = 0; i <= 10; ++i) {
      Joints q = slope * (0.01 * i);
      q[1] -= 1e-3;
      c->compute(i, q, Joints::Zero(), tau, q_ref, dq_ref);
    }
    EXPECT_NEAR(tau[1], 1e3 * 1e-3 * 0.1, 1e-12) << direction;
  }
}

TEST(PositionDomainPid, HandsOverToTheNextMasterWhereItsSegmentEnds) {
  // joint 1 leads from node 0 to 50 (0 → 1 rad), joint 2 from 50 to 100 (0.2 → 1.2 rad)
  Reference r;
  for (int k = 0; k <= 100; ++k) {
    Joints q = Joints::Zero(), t = Joints::Zero();
    if (k <= 50) {
      q[0] = k / 50.0, q[1] = 0.2 * k / 50.0, t[0] = 1, t[1] = 0.2;
    } else {
      q[0] = 1 + 0.2 * (k - 50) / 50.0, q[1] = 0.2 + (k - 50) / 50.0, t[0] = 0.2, t[1] = 1;
    }
    r.q.push_back(q);
    r.dq.push_back(Joints::Zero());
    r.gravity.push_back(Joints::Zero());
    r.x.push_back(Vec3::Zero());
    r.path_q.push_back(q);
    r.path_tangent.push_back(t);
    r.path_gravity.push_back(Joints::Zero());
  }
  r.segments = {{0, 1, 0, 50, 50}, {1, 1, 50, 100, 100}};
  ControllerOptions o;
  o.gravity_feedforward = false;
  auto c = make_controller(ControllerKind::Pdc, robot_model("ur5"), r, gains(1e4, 0, 0), o);
  Joints tau, q_ref, dq_ref;
  // in the first segment joint 2 follows joint 1's measured position
  c->compute(25, r.q[25], Joints::Zero(), tau, q_ref, dq_ref);
  EXPECT_NEAR(q_ref[1], 0.1, 1e-12);
  EXPECT_NEAR(q_ref[0], r.q[25][0], 1e-12);  // the master's own time reference
  // past node 50 joint 1 has reached its end: joint 2 leads, joint 1 follows it
  Joints q = r.q[75];
  q[1] += 0.01;  // joint 2 ahead of its time reference
  c->compute(75, q, Joints::Zero(), tau, q_ref, dq_ref);
  EXPECT_NEAR(q_ref[1], r.q[75][1], 1e-12);
  EXPECT_NEAR(q_ref[0], 1 + 0.2 * (q[1] - 0.2), 1e-12);  // on the path at joint 2's position
  EXPECT_NEAR(tau[0], 1e4 * (q_ref[0] - q[0]), 1e-9);
}

TEST(Pid, SaturatedJointsStopIntegrating) {
  Joints slope = Joints::Constant(1);
  const Reference r = line_reference(slope);
  ControllerOptions o;
  o.gravity_feedforward = false;
  const RobotModel& robot = robot_model("ur5");
  auto c = make_controller(ControllerKind::Tdc, robot, r, gains(1e6, 0, 1e6), o);
  Joints tau, q_ref, dq_ref;
  const Joints q = r.q[0] - Joints::Constant(1.0);  // far behind: saturated output
  for (int k = 0; k < 200; ++k) c->compute(0, q, Joints::Zero(), tau, q_ref, dq_ref);
  // back on the reference: nothing was integrated while saturated
  c->compute(0, r.q[0], Joints::Zero(), tau, q_ref, dq_ref);
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(tau[j], 0, 1e-9) << j;
}

}  // namespace
}  // namespace urtrace
